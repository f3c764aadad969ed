//! `crackdamp info`: summary of a crack file — N, mean semi-length (Eq. 43), interaction
//! coefficient I (Eq. 42), bounding box of the centres and the minimum centre distance.

use super::{CmdResult, print_json, read_cracks};
use crackdamp::population::neighbour_summary;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Crack CSV file (header x,y,a,phi).
    pub cracks: PathBuf,
    /// Print JSON {"n","mean_a","interaction_coefficient","bounding_box":[xmin,ymin,xmax,ymax],
    /// "min_centre_distance"} (the last is null for a single crack).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args) -> CmdResult {
    let set = read_cracks(&a.cracks)?;
    // I (Eq. 42) and the minimum centre distance from one nearest-neighbour search.
    let nb = neighbour_summary(&set);
    let (i, dmin) = (nb.interaction, nb.min_centre_distance);
    let (x0, y0, x1, y1) = set.bounding_box();
    if a.json {
        print_json(&serde_json::json!({
            "n": set.len(),
            "mean_a": set.mean_a(),
            "interaction_coefficient": i,
            "bounding_box": [x0, y0, x1, y1],
            "min_centre_distance": dmin,
        }));
    } else {
        println!("n                        {}", set.len());
        println!("mean_a                   {}", set.mean_a());
        println!("interaction_coefficient  {i}  (Eq. 42; 0 for a single crack)");
        println!("bounding_box             {x0} {y0} {x1} {y1}  (centres: xmin ymin xmax ymax)");
        match dmin {
            Some(d) => println!("min_centre_distance      {d}"),
            None => println!("min_centre_distance      none (single crack)"),
        }
    }
    Ok(ExitCode::SUCCESS)
}
