//! The ratios of the `runtime` bench: every kernel's median time over the C
//! references of the same group (the same size and scalar, the same run),
//! as a markdown table.
//!
//! `cargo bench -p modal-benches --bench runtime` first, then
//! `cargo run --release -p modal-benches --example runtime_ratios [CRITERION_DIR]`
//! (default `$CARGO_TARGET_DIR/criterion`, else `target/criterion`).

use std::collections::BTreeMap;
use std::path::PathBuf;

/// The C references every kernel is divided by, as the bench names them.
const C_O3: &str = "C dense -O3";
const C_FAST: &str = "C dense -O3 -ffast-math";

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| {
        let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
        PathBuf::from(target).join("criterion")
    });
    // (modes, group) -> function -> median (ns): sizes in increasing order.
    let mut groups: BTreeMap<(u32, String), BTreeMap<String, f64>> = BTreeMap::new();
    let modes = |g: &str| {
        g.split('(')
            .nth(1)
            .and_then(|t| t.split(' ').next()?.parse().ok())
            .unwrap_or(0)
    };
    for group in std::fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))? {
        for bench in std::fs::read_dir(group?.path())? {
            let new = bench?.path().join("new");
            let (Ok(meta), Ok(est)) = (
                std::fs::read_to_string(new.join("benchmark.json")),
                std::fs::read_to_string(new.join("estimates.json")),
            ) else {
                continue;
            };
            let meta: serde_json::Value = serde_json::from_str(&meta)?;
            let est: serde_json::Value = serde_json::from_str(&est)?;
            let (Some(g), Some(f), Some(median)) = (
                meta["group_id"].as_str(),
                meta["function_id"].as_str(),
                est["median"]["point_estimate"].as_f64(),
            ) else {
                continue;
            };
            if g.starts_with("runtime ") {
                groups.entry((modes(g), g.into())).or_default().insert(f.into(), median);
            }
        }
    }
    println!("| group | kernel | median | / C -O3 | / C -O3 -ffast-math |");
    println!("|---|---|---|---|---|");
    for ((_, g), kernels) in &groups {
        let (o3, fast) = (kernels.get(C_O3).copied(), kernels.get(C_FAST).copied());
        for (k, t) in kernels {
            let ratio = |c: Option<f64>| c.map_or("-".to_string(), |c| format!("{:.2}x", t / c));
            println!("| {g} | {k} | {t:.1} ns | {} | {} |", ratio(o3), ratio(fast));
        }
    }
    Ok(())
}
