//! A designed discrete controller as source code for a firmware project:
//! Rust (const arrays and a constructor of the
//! [`runtime::ModalController`](crate::runtime::ModalController)) or a C
//! header (`static const` arrays and a step function doing the runtime's
//! arithmetic in the same order).
//!
//! Every number is written with 17 significant digits (`{:.16e}`), which
//! round-trips an `f64` exactly.

use crate::design::DiscreteDesign;
use core::fmt::Write;
use faer::Mat;

/// A number that reads back as the same `f64`.
pub fn literal(v: f64) -> String {
    format!("{v:.16e}")
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn rust_matrix(out: &mut String, name: &str, m: &Mat<f64>) {
    let (r, c) = (m.nrows(), m.ncols());
    let _ = writeln!(out, "pub const {name}: [[f64; {c}]; {r}] = [");
    for row in rows(m) {
        let items: Vec<String> = row.iter().map(|&v| literal(v)).collect();
        let _ = writeln!(out, "    [{}],", items.join(", "));
    }
    let _ = writeln!(out, "];");
}

fn rust_vector(out: &mut String, name: &str, v: &[f64]) {
    let items: Vec<String> = v.iter().map(|&x| literal(x)).collect();
    let _ = writeln!(out, "pub const {name}: [f64; {}] = [{}];", v.len(), items.join(", "));
}

/// Rust source of `design`: a module body with `NX`, `NY`, `NU`, `TS`,
/// the matrices `AD`, `BD`, `LD`, `CD`, `DD`, `K`, the limits `U_MIN`,
/// `U_MAX` (f64), and `pub fn controller<T: Float>() -> ModalController<T, NX, NY, NU>`
/// rounding them to T. Depends on `modal_core::runtime` only (no_std).
pub fn rust_source(design: &DiscreteDesign) -> String {
    let (nx, ny, nu) = design.sizes();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "//! Discrete modal controller exported by modal-core: observer modes {:?}, sample time {} s.\n\
         //! Predictor-form observer: u = clamp(-K x), x <- AD x + BD u + LD (y - CD x - DD u).\n\
         use modal_core::runtime::{{Float, ModalController}};\n",
        design.modes,
        literal(design.ts)
    );
    let _ = writeln!(
        s,
        "pub const NX: usize = {nx};\npub const NY: usize = {ny};\npub const NU: usize = {nu};"
    );
    let _ = writeln!(s, "/// Sample time (s).\npub const TS: f64 = {};", literal(design.ts));
    rust_matrix(&mut s, "AD", &design.ad);
    rust_matrix(&mut s, "BD", &design.bd);
    rust_matrix(&mut s, "LD", &design.ld);
    rust_matrix(&mut s, "CD", &design.cd);
    rust_matrix(&mut s, "DD", &design.dd);
    rust_matrix(&mut s, "K", &design.k);
    rust_vector(&mut s, "U_MIN", &design.u_min);
    rust_vector(&mut s, "U_MAX", &design.u_max);
    let _ = writeln!(
        s,
        "\nfn cast<T: Float, const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[T; C]; R] {{\n    \
         core::array::from_fn(|i| core::array::from_fn(|j| T::from_f64(m[i][j])))\n}}\n\n\
         /// The controller, every entry rounded to `T`.\n\
         pub fn controller<T: Float>() -> ModalController<T, NX, NY, NU> {{\n    \
         ModalController::new(cast(&AD), cast(&BD), cast(&LD), cast(&CD), cast(&DD), cast(&K)).with_limits(\n        \
         core::array::from_fn(|i| T::from_f64(U_MIN[i])),\n        \
         core::array::from_fn(|i| T::from_f64(U_MAX[i])),\n    )\n}}"
    );
    s
}

/// Scalar type of the C export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CScalar {
    /// `double`.
    Double,
    /// `float` (literals rounded by the compiler, suffix `f`).
    Float,
}

fn c_number(v: f64, scalar: CScalar) -> String {
    let lim = match scalar {
        CScalar::Double => f64::MAX,
        CScalar::Float => f32::MAX as f64,
    };
    if v >= lim {
        "INFINITY".into()
    } else if v <= -lim {
        "-INFINITY".into()
    } else {
        match scalar {
            CScalar::Double => literal(v),
            CScalar::Float => format!("{}f", literal(v)),
        }
    }
}

/// A C99 header for `design`, all names prefixed by `prefix` (a C
/// identifier): `PREFIX_NX/NY/NU`, `static const` arrays `prefix_ad` ..
/// `prefix_u_max`, a state struct `prefix_state` and
/// `static inline void prefix_step(prefix_state *s, const T *y, T *u)`
/// doing the runtime's arithmetic in the same order (build with
/// `-ffp-contract=off` for bit-identical results to the Rust runtime).
pub fn c_header(design: &DiscreteDesign, prefix: &str, scalar: CScalar) -> String {
    let (nx, ny, nu) = design.sizes();
    let t = match scalar {
        CScalar::Double => "double",
        CScalar::Float => "float",
    };
    let up = prefix.to_ascii_uppercase();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* Discrete modal controller exported by modal-core: observer modes {:?}, sample time {} s.\n \
         * Predictor-form observer: u = clamp(-K x), x <- Ad x + Bd u + Ld (y - Cd x - Dd u). */\n\
         #ifndef {up}_H\n#define {up}_H\n#include <math.h>\n#include <string.h>\n\n\
         #define {up}_NX {nx}\n#define {up}_NY {ny}\n#define {up}_NU {nu}\n#define {up}_TS {}\n",
        design.modes,
        literal(design.ts),
        literal(design.ts)
    );
    let mat = |s: &mut String, name: &str, m: &Mat<f64>, r: &str, c: &str| {
        let _ = writeln!(s, "static const {t} {prefix}_{name}[{up}_{r}][{up}_{c}] = {{");
        for row in rows(m) {
            let items: Vec<String> = row.iter().map(|&v| c_number(v, scalar)).collect();
            let _ = writeln!(s, "    {{{}}},", items.join(", "));
        }
        let _ = writeln!(s, "}};");
    };
    mat(&mut s, "ad", &design.ad, "NX", "NX");
    mat(&mut s, "bd", &design.bd, "NX", "NU");
    mat(&mut s, "ld", &design.ld, "NX", "NY");
    mat(&mut s, "cd", &design.cd, "NY", "NX");
    mat(&mut s, "dd", &design.dd, "NY", "NU");
    mat(&mut s, "k", &design.k, "NU", "NX");
    for (name, v) in [("u_min", &design.u_min), ("u_max", &design.u_max)] {
        let items: Vec<String> = v.iter().map(|&x| c_number(x, scalar)).collect();
        let _ = writeln!(
            s,
            "static const {t} {prefix}_{name}[{up}_NU] = {{{}}};",
            items.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\n/** Observer estimate [eta_hat; eta_hat']; zero-initialise (or memset) to reset. */\n\
         typedef struct {{ {t} x[{up}_NX]; }} {prefix}_state;\n\n\
         /** One sample: reads y[{up}_NY], writes the forces u[{up}_NU], advances the estimate. */\n\
         static inline void {prefix}_step({prefix}_state *s, const {t} *y, {t} *u) {{\n    \
         {t} e[{up}_NY], xn[{up}_NX];\n    int i, j;\n    \
         for (i = 0; i < {up}_NU; i++) {{\n        {t} acc = 0;\n        \
         for (j = 0; j < {up}_NX; j++) acc = acc - {prefix}_k[i][j] * s->x[j];\n        \
         if (acc > {prefix}_u_max[i]) acc = {prefix}_u_max[i];\n        \
         if (acc < {prefix}_u_min[i]) acc = {prefix}_u_min[i];\n        u[i] = acc;\n    }}\n    \
         for (i = 0; i < {up}_NY; i++) {{\n        {t} acc = y[i];\n        \
         for (j = 0; j < {up}_NX; j++) acc = acc - {prefix}_cd[i][j] * s->x[j];\n        \
         for (j = 0; j < {up}_NU; j++) acc = acc - {prefix}_dd[i][j] * u[j];\n        e[i] = acc;\n    }}\n    \
         for (i = 0; i < {up}_NX; i++) {{\n        {t} acc = 0;\n        \
         for (j = 0; j < {up}_NX; j++) acc = acc + {prefix}_ad[i][j] * s->x[j];\n        \
         for (j = 0; j < {up}_NU; j++) acc = acc + {prefix}_bd[i][j] * u[j];\n        \
         for (j = 0; j < {up}_NY; j++) acc = acc + {prefix}_ld[i][j] * e[j];\n        xn[i] = acc;\n    }}\n    \
         memcpy(s->x, xn, sizeof xn);\n}}\n\n#endif /* {up}_H */"
    );
    s
}
