//! `trackplan probe`: the whole link budget at one point.

use anyhow::Result;
use clap::Args;

use super::files::bad;
use super::input::ScenarioInput;
use super::output::write_stdout;

#[derive(Args, Debug)]
pub struct ProbeArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// The point: X,Y in metres on the area's plane, or X,Y,Z with the altitude.
    #[arg(long, value_name = "X,Y[,Z]", allow_hyphen_values = true)]
    pub at: String,
    /// Fly at this altitude instead of the scenario's, m (or give it as the third value of --at).
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub altitude: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &ProbeArgs) -> Result<()> {
    let values: Vec<f64> =
        a.at.split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad(format!("--at {}: give X,Y or X,Y,Z in metres", a.at)))?;
    let (x, y, z) = match values.as_slice() {
        [x, y] => (*x, *y, a.altitude),
        [x, y, z] if a.altitude.is_none() => (*x, *y, Some(*z)),
        [_, _, _] => return Err(bad("--at X,Y,Z and --altitude: give the altitude once")),
        _ => return Err(bad(format!("--at {}: give X,Y or X,Y,Z in metres", a.at))),
    };
    let mut scenario = a.input.load()?;
    let area = scenario.area();
    if !(0.0..=area.width_m).contains(&x) || !(0.0..=area.height_m).contains(&y) {
        return Err(bad(format!(
            "--at {}: ({x}, {y}) lies outside the area [0, {}] x [0, {}] m",
            a.at, area.width_m, area.height_m
        )));
    }
    if let Some(z) = z {
        scenario = scenario.with_altitude(z).map_err(bad)?;
    }
    let p = trackplan::probe::probe(&scenario, trackplan::hex::PointM::new(x, y), None);
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&p)?;
        t.push('\n');
        t
    } else {
        trackplan::formats::probe_text(&p)
    };
    write_stdout(text.as_bytes())
}
