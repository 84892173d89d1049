//! Write `DIR/viewer.html` for the finished run in `DIR`.
//!
//! ```text
//! cargo run -p rvdock-plot --example write_viewer -- DIR [--max-body-samples N]
//!     [--corridor ID:AX,AY,AZ:UX,UY,UZ:HALF_ANGLE_DEG:START_M]...
//! ```
//!
//! `--corridor` adds an approach corridor to servicer ID (apex and axis in the target body
//! frame, drawn as the cone alone), for runs whose scenario defines none.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rvdock_plot::viewer::Corridor;
use rvdock_plot::{write_viewer, ViewerData, ViewerOptions};

fn vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{x}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    v.try_into()
        .map_err(|_| format!("`{s}` is not three comma-separated numbers"))
}

fn corridor(s: &str) -> Result<(usize, Corridor), String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [id, apex, axis, angle, start] = parts[..] else {
        return Err(format!(
            "--corridor {s}: expected ID:AX,AY,AZ:UX,UY,UZ:HALF_ANGLE_DEG:START_M"
        ));
    };
    let id = id
        .parse::<usize>()
        .map_err(|_| format!("--corridor {s}: `{id}` is not a servicer id"))?;
    let axis = vec3(axis).map_err(|e| format!("--corridor {s}: axis: {e}"))?;
    let n = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
    Ok((
        id,
        Corridor {
            apex_m: vec3(apex).map_err(|e| format!("--corridor {s}: apex: {e}"))?,
            axis: axis.map(|a| a / n),
            half_angle_rad: angle
                .parse::<f64>()
                .map_err(|_| format!("--corridor {s}: `{angle}` is not an angle"))?
                .to_radians(),
            start_distance_m: start
                .parse::<f64>()
                .map_err(|_| format!("--corridor {s}: `{start}` is not a distance"))?,
            pyramid_edges: Vec::new(),
        },
    ))
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut dir = None;
    let mut opts = ViewerOptions::default();
    let mut corridors = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--max-body-samples" => {
                let v = args.next().ok_or("--max-body-samples needs a number")?;
                opts.max_body_samples = v
                    .parse()
                    .map_err(|_| format!("--max-body-samples: `{v}` is not a count"))?;
            }
            "--corridor" => {
                corridors.push(corridor(&args.next().ok_or("--corridor needs a value")?)?)
            }
            _ if dir.is_none() && !a.starts_with("--") => dir = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument `{a}`")),
        }
    }
    let dir = dir.ok_or("usage: write_viewer DIR [--max-body-samples N] [--corridor …]")?;
    let t0 = Instant::now();
    let mut data = ViewerData::from_dir(&dir, &opts).map_err(|e| e.to_string())?;
    for (id, c) in corridors {
        let s = data
            .servicers
            .iter_mut()
            .find(|s| s.id == id)
            .ok_or(format!("--corridor: no servicer {id} in the run"))?;
        s.corridor = Some(c);
    }
    let path = write_viewer(&dir, &data).map_err(|e| e.to_string())?;
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    println!(
        "wrote {} ({bytes} bytes, {} frames, stride {}) in {:.3} s",
        path.display(),
        data.t_s.len(),
        data.stride,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
