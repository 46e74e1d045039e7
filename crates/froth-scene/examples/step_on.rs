//! Steps a checkpoint on with some of its scene's parameters changed, printing where the
//! liquid is densest and fastest after every step: for finding which setting a divergence or a
//! squeeze depends on (docs/reproduction.md, "Long steps squeezed the floor and the corner").
//!
//!     cargo run --release -p froth-scene --example step_on -- \
//!         RUN_DIR/checkpoints/frame_00102.ckpt 3.5 time_step.max=0.0005 [save=OUT.ckpt] [threads=N]
//!
//! With no KEY=VALUE it steps the checkpoint's own scene on, as `froth run --resume` would,
//! watching each step (threads=N: worker threads, 0 or none given: every core). A checkpoint
//! resumes only with the scene it was written with; this tool is for experiments: it writes no
//! frames, only, with `save=OUT.ckpt`, the state it reached (with the changed scene, so this
//! tool can step it on again). Each line: the time,
//! the step, the densest particle (over the rest density) and the fastest, each with its
//! distance from the z axis and its height [mm], and how many particles are over 3 %. The last
//! line gives the worst.

use std::path::PathBuf;
use std::process::ExitCode;

fn run(args: &[String]) -> Result<(), String> {
    let [path, until, sets @ ..] = args else {
        return Err(
            "usage: step_on CHECKPOINT UNTIL_SECONDS [KEY=VALUE ...] [save=OUT.ckpt] [threads=N]"
                .into(),
        );
    };
    let path = PathBuf::from(path);
    let until: f64 = until
        .parse()
        .map_err(|_| format!("UNTIL_SECONDS: `{until}` is not a number"))?;
    let save = sets
        .iter()
        .find_map(|s| s.strip_prefix("save="))
        .map(PathBuf::from);
    let threads = match sets.iter().find_map(|s| s.strip_prefix("threads=")) {
        None => 0,
        Some(n) => n
            .parse::<usize>()
            .map_err(|_| format!("threads={n}: allowed a whole number, 0 for every core"))?,
    };
    let overrides = sets
        .iter()
        .filter(|s| !s.starts_with("save=") && !s.starts_with("threads="))
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .ok_or_else(|| format!("`{s}`: allowed KEY=VALUE, e.g. time_step.max=0.0005"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (header, state) = froth_io::checkpoint::read(&path).map_err(|e| e.to_string())?;
    let scene = froth_scene::load_str(&header.scene, &path, &overrides, false)
        .map_err(|e| e.to_string())?;
    let params = froth_scene::build(&scene, threads, None).map_err(|e| e.to_string())?;
    let mut w = froth_core::World::restore(params, state).map_err(|e| e.to_string())?;
    if until.is_nan() || until <= w.time() {
        return Err(format!(
            "UNTIL_SECONDS {until}: the checkpoint is at {} s; allowed a later time",
            w.time()
        ));
    }
    let rho0 = w.params().liquid.rest_density;
    let (mut worst, mut fastest): (f64, f64) = (0.0, 0.0);
    while w.time() < until - 1e-12 {
        let dt = w.step(until - w.time()).map_err(|e| e.to_string())?;
        let rho = w.densities();
        let p = w.liquid();
        let (mut im, mut iv, mut over) = (0, 0, 0);
        for i in 0..rho.len() {
            if rho[i] > rho[im] {
                im = i;
            }
            if p.v[i].length() > p.v[iv].length() {
                iv = i;
            }
            over += (rho[i] > 1.03 * rho0) as usize;
        }
        let rz = |i: usize| (p.x[i].truncate().length() * 1e3, p.x[i].z * 1e3);
        let ((rm, zm), (rv, zv)) = (rz(im), rz(iv));
        let excess = rho[im] / rho0 - 1.0;
        worst = worst.max(excess);
        fastest = fastest.max(p.v[iv].length());
        println!(
            "{:.6} s  dt {:.2e}  densest {:+.1} % at ({rm:.1}, {zm:.1}) mm  fastest {:.3} m/s at ({rv:.1}, {zv:.1}) mm  over 3 %: {over}",
            w.time(),
            dt,
            100.0 * excess,
            p.v[iv].length()
        );
    }
    println!(
        "worst: densest {:+.1} %, fastest {fastest:.3} m/s",
        100.0 * worst
    );
    if let Some(out) = save {
        let state = w.state();
        let h = froth_io::checkpoint::header(
            &state,
            &scene.to_toml(),
            header.frame,
            header.frame_times.clone(),
        );
        froth_io::write_atomic(&out, &froth_io::checkpoint::encode(&h, &state))
            .map_err(|e| format!("save={}: {e}", out.display()))?;
        println!("saved {}", out.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(m) => {
            eprintln!("step_on: {m}");
            ExitCode::from(2)
        }
    }
}
