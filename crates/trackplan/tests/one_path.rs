//! The one planning path: a prepared scenario's plan carries every figure of its flight, an instance
//! file of the same graph plans the same path, and a mission's legs deliver what the plan does.

use trackplan::geo::{LocalTangentPlane, MissionFormat, MissionOptions};
use trackplan::missions::mission_file;
use trackplan::pipeline::{plan_instance, PlanRequest, Prepared};
use trackplan::plan::PlanStatus;
use trackplan::planner::Budget;
use trackplan::scenario::{city_3d_demo, Preset, Scenario};

fn budget() -> Budget {
    Budget {
        time_ms: None,
        max_labels: Some(3_000_000),
        ..Budget::default()
    }
}

fn city_3d() -> Prepared {
    Prepared::new(city_3d_demo(11).validate().unwrap())
}

/// The 3-D demo with a band closed below 45 m across the whole area between O and D: every path
/// climbs over it, so the plan flies at least two layers.
fn city_3d_with_a_band() -> Prepared {
    let mut raw = city_3d_demo(11);
    raw.airspace.no_fly.push(trackplan::scenario::RawZone {
        name: Some("band".to_string()),
        polygon_m: Some(vec![
            vec![0.0, 950.0],
            vec![2000.0, 950.0],
            vec![2000.0, 1050.0],
            vec![0.0, 1050.0],
        ]),
        polygon_latlon: None,
        floor_m: None,
        ceiling_m: Some(45.0),
    });
    Prepared::new(raw.validate().unwrap())
}

#[test]
fn a_3d_plan_carries_altitude_speed_and_time_and_its_legs_deliver_what_it_plans() {
    let prepared = city_3d_with_a_band();
    let request = PlanRequest::new()
        .with_delta(0.9)
        .unwrap()
        .with_budget(budget());
    let plan = prepared.plan(&request).unwrap();
    assert_eq!(plan.status(), PlanStatus::Optimal);
    assert!(plan.is_flight());
    let planned = plan.planned().unwrap();
    let fl = prepared.scenario().flight();
    // Every point's altitude is a layer's (or the ground at O and D), the time adds up, and each
    // speed is one of the scenario's speeds or rates.
    let first = planned.path.first().unwrap().flight.unwrap();
    let last = planned.path.last().unwrap().flight.unwrap();
    assert_eq!((first.z_m, first.t_s, first.speed_m_per_s), (0.0, 0.0, 0.0));
    assert_eq!(last.z_m, 0.0);
    assert!((last.t_s - planned.delay_s).abs() < 1e-9 * planned.delay_s);
    let rates = [fl.climb_rate_m_per_s, fl.descent_rate_m_per_s];
    let mut layers_flown = Vec::new();
    for p in &planned.path[1..planned.path.len() - 1] {
        let f = p.flight.unwrap();
        assert!(fl.altitudes_m.contains(&f.z_m), "{f:?}");
        assert!(
            fl.speeds_m_per_s.contains(&f.speed_m_per_s) || rates.contains(&f.speed_m_per_s),
            "{f:?}"
        );
        if !layers_flown.contains(&f.z_m) {
            layers_flown.push(f.z_m);
        }
    }
    assert!(
        layers_flown.len() > 1,
        "the plan climbs over the band: {layers_flown:?}"
    );
    let figures = planned.flight.unwrap();
    assert!(figures.battery_left_wh.unwrap() < fl.battery_wh.unwrap());
    assert!(plan.lower_bound_s().unwrap() <= planned.delay_s * (1.0 + 1e-9));

    // The mission's legs: unmerged, they deliver exactly the plan's ratio (each on the map of the
    // layer it flies); merged, never less.
    let plane = LocalTangentPlane::new(48.137, 11.575, 0.0).unwrap();
    let mission = mission_file(
        &prepared,
        planned,
        &plane,
        MissionFormat::QgcPlan,
        MissionOptions::default(),
        "test".into(),
    )
    .unwrap();
    let legs = mission.legs;
    assert!(
        (legs.planned.delivery_ratio - planned.delivery_ratio).abs() < 1e-9,
        "legs {} against the plan's {}",
        legs.planned.delivery_ratio,
        planned.delivery_ratio
    );
    assert!((legs.planned.time_s - planned.delay_s).abs() < 1e-6);
    assert!(legs.flown.delivery_ratio >= legs.planned.delivery_ratio - 1e-12);
}

#[test]
fn an_instance_file_of_the_graph_plans_the_same_path_with_the_same_figures() {
    let prepared = city_3d();
    let request = PlanRequest::new()
        .with_delta(0.8)
        .unwrap()
        .with_budget(budget());
    let plan = prepared.plan(&request).unwrap();
    let instance = prepared.instance(&request).unwrap();
    let from_file = plan_instance(
        &trackplan::instance_file::parse(&trackplan::instance_file::to_json(&instance)).unwrap(),
        &budget(),
    )
    .unwrap();
    let (a, b) = (plan.planned().unwrap(), from_file.planned().unwrap());
    assert_eq!(plan.status(), from_file.status());
    assert_eq!(
        a.path.iter().map(|p| p.id).collect::<Vec<_>>(),
        b.path.iter().map(|p| p.id).collect::<Vec<_>>()
    );
    assert_eq!(a.delay_s, b.delay_s);
    assert_eq!(a.delivery_ratio, b.delivery_ratio);
    // The file knows no battery size and no altitudes, but the energy, the gap and the time bound.
    let (fa, fb) = (a.flight.unwrap(), b.flight.unwrap());
    assert_eq!(fa.energy_j, fb.energy_j);
    assert_eq!(fa.longest_gap_s, fb.longest_gap_s);
    assert_eq!(fb.battery_left_wh, None);
    assert!(from_file.is_flight());
    assert_eq!(plan.lower_bound_s(), from_file.lower_bound_s());
}

#[test]
fn a_flat_plan_keeps_the_papers_figures_and_refuses_bad_requests() {
    let prepared = Prepared::new(Scenario::preset(Preset::Demo, 25, 11).unwrap());
    let plan = prepared
        .plan(&PlanRequest::new().with_delta(0.9).unwrap())
        .unwrap();
    assert!(!plan.is_flight());
    assert!(plan
        .planned()
        .unwrap()
        .path
        .iter()
        .all(|p| p.flight.is_none()));
    let err = PlanRequest::new().with_delta(1.5).unwrap_err().to_string();
    assert!(err.starts_with("delta: "), "{err}");
    let err = prepared
        .plan(&PlanRequest::new().with_origin_m(trackplan::hex::PointM::new(-1.0, 5.0)))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("origin_m: "), "{err}");
    let o = prepared.scenario().mission().origin_m;
    let err = prepared
        .plan(&PlanRequest::new().with_destination_m(o))
        .unwrap_err()
        .to_string();
    assert!(err.contains("same AU"), "{err}");
}

#[test]
fn a_preset_with_a_fixed_layout_refuses_a_station_count() {
    let err = trackplan::scenario::RawScenario::preset_with(Preset::City, Some(5), None)
        .unwrap_err()
        .to_string();
    assert_eq!(err, "bs: the city preset has a fixed layout of stations");
    assert!(trackplan::scenario::RawScenario::preset_with(Preset::Demo, Some(5), None).is_ok());
}

#[test]
fn a_plan_cut_by_its_budget_says_what_is_proven_and_that_the_tie_is_not() {
    let prepared = Prepared::new(Scenario::preset(Preset::Demo, 25, 11).unwrap());
    let tiny = Budget {
        time_ms: None,
        max_labels: Some(3),
        ..Budget::default()
    };
    let plan = prepared
        .plan(
            &PlanRequest::new()
                .with_delta(0.9)
                .unwrap()
                .with_budget(tiny),
        )
        .unwrap();
    assert_eq!(plan.status(), PlanStatus::Budget);
    let file: serde_json::Value =
        serde_json::from_str(&trackplan::formats::plan_json(&plan)).unwrap();
    assert_eq!(file["ties"], "unproven");
    assert_eq!(file["least_time_proven"], plan.least_time_proven());
    // A proven plan writes neither (its bytes are those of earlier releases).
    let proven = prepared
        .plan(&PlanRequest::new().with_delta(0.9).unwrap())
        .unwrap();
    assert_eq!(proven.status(), PlanStatus::Optimal);
    let file: serde_json::Value =
        serde_json::from_str(&trackplan::formats::plan_json(&proven)).unwrap();
    assert!(file.get("ties").is_none() && file.get("least_time_proven").is_none());
}
