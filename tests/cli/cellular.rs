//! Cellular scenarios through the real binary: the loss over the joint large-scale states, its
//! columns, `probe`'s distribution per direction, and the refusal of bad link-layer values.

use crate::common;

use common::*;

#[test]
fn the_city_map_has_the_state_columns_and_loses_little() {
    let dir = tempdir();
    let d = dir.path();
    // A coarse city: a = 50 m.
    let (text, _) = ok_in(d, &["scenario", "--preset", "city"]);
    std::fs::write(
        d.join("c.toml"),
        text.replacen("au_radius_m = 10.0", "au_radius_m = 50.0", 1),
    )
    .unwrap();
    for z in ["1.5", "30", "60", "120"] {
        let (_, err) = ok_in(
            d,
            &["coverage", "c.toml", "--altitude", z, "--out", "c.csv"],
        );
        assert!(err.contains("100.0% with a link"), "{z}: {err}");
        let csv = read_text(&d.join("c.csv"));
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (loss, p10, p50, share, se) = (
            col("p_loss"),
            col("sinr_p10_db"),
            col("sinr_p50_db"),
            col("serving_share"),
            col("p_loss_se"),
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        let mean_loss = rows.iter().map(|r| r[loss]).sum::<f64>() / rows.len() as f64;
        assert!(mean_loss < 0.02, "{z}: mean loss {mean_loss}");
        for r in &rows {
            assert!(r[p10] <= r[p50], "{z}: {r:?}");
            assert!(r[share] > 0.0 && r[share] <= 1.0);
            assert!(r[se] >= 0.0 && r[se] < 0.05);
        }
    }
    // The same map twice: the same bytes (seeded states).
    let first = read_text(&d.join("c.csv"));
    ok_in(
        d,
        &["coverage", "c.toml", "--altitude", "120", "--out", "c.csv"],
    );
    assert_eq!(read_text(&d.join("c.csv")), first);
}

#[test]
fn probe_prints_the_sinr_distribution_of_each_direction() {
    let dir = tempdir();
    let d = dir.path();
    let (out, _) = ok_in(d, &["probe", "--preset", "city", "--at", "1100,1050,100"]);
    for needle in [
        "large-scale states",
        "downlink SINR p10",
        "uplink SINR p10",
        "most frequent server",
    ] {
        assert!(out.contains(needle), "{needle}: {out}");
    }
    let (json, _) = ok_in(
        d,
        &[
            "probe",
            "--preset",
            "city",
            "--at",
            "1100,1050,100",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let st = &v["states"];
    assert_eq!(st["draws"], 256);
    for dir in ["downlink", "uplink"] {
        let (a, b, c) = (
            st[dir]["p10_db"].as_f64().unwrap(),
            st[dir]["p50_db"].as_f64().unwrap(),
            st[dir]["p90_db"].as_f64().unwrap(),
        );
        assert!(a <= b && b <= c, "{dir}: {a} {b} {c}");
    }
}

#[test]
fn bad_link_layer_values_are_refused_naming_their_field() {
    let dir = tempdir();
    let d = dir.path();
    let (text, _) = ok_in(d, &["scenario", "--preset", "city"]);
    for (value, needle) in [
        ("harq_max_tx = 0", "radio.harq_max_tx"),
        ("harq_max_tx = 9", "radio.harq_max_tx"),
        ("q_out_db = nan", "radio.q_out_db"),
        (
            "shadowing_site_correlation = 1.01",
            "radio.shadowing_site_correlation",
        ),
        (
            "shadowing_site_correlation = -0.5",
            "radio.shadowing_site_correlation",
        ),
        ("pathloss_offset_db = 50.0", "radio.pathloss_offset_db"),
        ("shadowing_scale = 0.0", "radio.shadowing_scale"),
        ("state_draws = 1", "radio.state_draws"),
    ] {
        let bad = text.replacen("load = 0.5\n", &format!("load = 0.5\n{value}\n"), 1);
        std::fs::write(d.join("b.toml"), bad).unwrap();
        bad_in(d, &["coverage", "b.toml", "--out", "x.csv"], &[needle]);
        assert!(!d.join("x.csv").exists());
    }
    // Wrap-around needs a hexagonal layout: drop the last site.
    let cut = text.rfind("[[stations.list]]").unwrap();
    std::fs::write(d.join("w.toml"), &text[..cut]).unwrap();
    bad_in(
        d,
        &["coverage", "w.toml", "--out", "x.csv"],
        &["radio.wrap_around"],
    );
    assert!(!d.join("x.csv").exists());
}
