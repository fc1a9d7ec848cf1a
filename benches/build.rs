//! Compiles the plain C reference of the controller step (`c/dense_step.c`)
//! twice, at -O3 and at -O3 -ffast-math, for the `runtime` bench.

fn main() {
    println!("cargo:rerun-if-changed=c/dense_step.c");
    for (suffix, fast) in [("o3", false), ("fast", true)] {
        let mut build = cc::Build::new();
        build
            .file("c/dense_step.c")
            .opt_level(3)
            .define("SUFFIX", suffix)
            .flag("-std=c99");
        if fast {
            build.flag("-ffast-math");
        }
        build.compile(&format!("dense_step_{suffix}"));
    }
}
