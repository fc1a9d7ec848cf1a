//! Generated C99: one header, no dependency but `<math.h>`.

use super::{literal, CScalar};
use crate::design::{ControllerForm, DesignError, DiscreteDesign};
use crate::runtime::FaultPolicy;
use core::fmt::Write;

/// A C expression for `v` as `scalar`: `INFINITY` beyond its range, else
/// a literal that reads back as the runtime's value (`f32`: rounded
/// first, 9 digits).
fn number(v: f64, scalar: CScalar) -> String {
    let lim = match scalar {
        CScalar::Double => f64::MAX,
        CScalar::Float => f32::MAX as f64,
    };
    match scalar {
        _ if v > lim => "INFINITY".into(),
        _ if v < -lim => "-INFINITY".into(),
        CScalar::Double => literal(v),
        CScalar::Float => format!("{:.8e}f", v as f32),
    }
}

/// The C step functions, `{p}` the prefix, `{P}` its upper case, `{t}`
/// the scalar; column-stored matrices, loops column by column so that the
/// compiler vectorises across rows with each row's order fixed.
const COMMON: &str = r#"
/** What a sample did: sensor = index of the first faulty sensor (-1: none), kind = {P}_FAULT_*, saturated = a force was clamped. */
typedef struct { int sensor; int kind; int saturated; } {p}_status;
#define {P}_FAULT_NONE 0
#define {P}_FAULT_NON_FINITE 1
#define {P}_FAULT_OUT_OF_RANGE 2

/* acc[i] = acc[i] + sum_j cols[j*n + i] v[j], j in order (sub: minus). */
static inline void {p}_add_cols({t} *acc, const {t} *cols, const {t} *v, int n, int m) {
    int i, j;
    for (j = 0; j < m; j++) { {t} vj = v[j]; for (i = 0; i < n; i++) acc[i] = acc[i] + cols[j * n + i] * vj; }
}
static inline void {p}_sub_cols({t} *acc, const {t} *cols, const {t} *v, int n, int m) {
    int i, j;
    for (j = 0; j < m; j++) { {t} vj = v[j]; for (i = 0; i < n; i++) acc[i] = acc[i] - cols[j * n + i] * vj; }
}
static inline int {p}_clamp({t} *u) {
    int i, sat = 0;
    for (i = 0; i < {P}_NU; i++) {
        {t} a = u[i];
        if (a > {p}_u_max[i]) a = {p}_u_max[i];
        if (a < {p}_u_min[i]) a = {p}_u_min[i];
        sat |= a != u[i];
        u[i] = a;
    }
    return sat;
}
static inline {p}_status {p}_check(const {t} *y) {
    {p}_status st = {-1, {P}_FAULT_NONE, 0};
    int i;
    for (i = 0; i < {P}_NY; i++) {
        if (!isfinite(y[i])) { st.sensor = i; st.kind = {P}_FAULT_NON_FINITE; break; }
        if (y[i] < {p}_y_min[i] || y[i] > {p}_y_max[i]) { st.sensor = i; st.kind = {P}_FAULT_OUT_OF_RANGE; break; }
    }
    return st;
}
static inline void {p}_count(unsigned *c, int event) { if (event && *c < 0xFFFFFFFFu) *c += 1; }
/* The force: u = clamp(0 - K x) or, on a fault, the policy's. */
static inline int {p}_force(const {t} *x, const {t} *u_last, int fault, {t} *u) {
    int i;
    if (fault && {P}_POLICY == {P}_POLICY_HOLD_FORCE) { for (i = 0; i < {P}_NU; i++) u[i] = u_last[i]; return 0; }
    if (fault && {P}_POLICY == {P}_POLICY_ZERO_FORCE) { for (i = 0; i < {P}_NU; i++) u[i] = 0; return 0; }
    for (i = 0; i < {P}_NU; i++) u[i] = 0;
    {p}_sub_cols(u, {p}_k, x, {P}_NU, {P}_NX);
    return {p}_clamp(u);
}
/* e = (y - Cd x) - Dd u (0 on a fault); x <- ((Ad x) + Bd u) + Ld e. */
static inline void {p}_observe({t} *x, int fault, const {t} *y, const {t} *u) {
    {t} e[{P}_NY], xn[{P}_NX];
    int i;
    for (i = 0; i < {P}_NY; i++) e[i] = fault ? 0 : y[i];
    if (!fault) { {p}_sub_cols(e, {p}_cd, x, {P}_NY, {P}_NX); {p}_sub_cols(e, {p}_dd, u, {P}_NY, {P}_NU); }
    {p}_transition(x, xn);
    {p}_add_cols(xn, {p}_bd, u, {P}_NX, {P}_NU);
    {p}_add_cols(xn, {p}_ld, e, {P}_NX, {P}_NY);
    for (i = 0; i < {P}_NX; i++) x[i] = xn[i];
}
"#;

const DENSE_AD: &str = r#"
/* x_next = 0 + Ad x (dense). */
static inline void {p}_transition(const {t} *x, {t} *xn) {
    int i;
    for (i = 0; i < {P}_NX; i++) xn[i] = 0;
    {p}_add_cols(xn, {p}_ad, x, {P}_NX, {P}_NX);
}
"#;

const MODAL_AD: &str = r#"
/* Per mode r: eta_next = (0 + p11 eta) + p12 eta', eta'_next = (0 + p21 eta) + p22 eta'. */
static inline void {p}_transition(const {t} *x, {t} *xn) {
    int r;
    for (r = 0; r < {P}_NM; r++) {
        xn[r] = ((({t})0 + {p}_ad[r] * x[r]) + {p}_ad[{P}_NM + r] * x[{P}_NM + r]);
        xn[{P}_NM + r] = ((({t})0 + {p}_ad[2 * {P}_NM + r] * x[r]) + {p}_ad[3 * {P}_NM + r] * x[{P}_NM + r]);
    }
}
"#;

const PREDICTOR: &str = r#"
/** Channel state: estimate, last force, event counts; zero-initialise to reset. */
typedef struct { {t} x[{P}_NX]; {t} u_last[{P}_NU]; unsigned saturated_samples, fault_samples; } {p}_state;

/** One sample: reads y[{P}_NY], writes the forces u[{P}_NU], advances the estimate. */
static inline {p}_status {p}_step({p}_state *s, const {t} *y, {t} *u) {
    {p}_status st = {p}_check(y);
    int fault = st.sensor >= 0, i;
    st.saturated = {p}_force(s->x, s->u_last, fault, u);
    {p}_observe(s->x, fault, y, u);
    for (i = 0; i < {P}_NU; i++) s->u_last[i] = u[i];
    {p}_count(&s->saturated_samples, st.saturated);
    {p}_count(&s->fault_samples, fault);
    return st;
}
"#;

const CURRENT: &str = r#"
/** Channel state: prediction x_bar, last force, counts, v = -H x_bar, the sample's y; zero-initialise to reset. */
typedef struct { {t} x[{P}_NX]; {t} u_last[{P}_NU]; unsigned saturated_samples, fault_samples; {t} v[{P}_NU]; {t} y[{P}_NY]; int fault; } {p}_state;

/** The latency path: reads y[{P}_NY], writes u = clamp(v - G y); call {p}_update after writing the forces. */
static inline {p}_status {p}_output({p}_state *s, const {t} *y, {t} *u) {
    {p}_status st = {p}_check(y);
    int fault = st.sensor >= 0, i;
    if (!fault) {
        for (i = 0; i < {P}_NU; i++) u[i] = s->v[i];
        {p}_sub_cols(u, {p}_g, y, {P}_NU, {P}_NY);
        for (i = 0; i < {P}_NY; i++) s->y[i] = y[i];
        st.saturated = {p}_clamp(u);
    } else {
        st.saturated = {p}_force(s->x, s->u_last, 1, u);
    }
    for (i = 0; i < {P}_NU; i++) s->u_last[i] = u[i];
    s->fault = fault;
    {p}_count(&s->saturated_samples, st.saturated);
    {p}_count(&s->fault_samples, fault);
    return st;
}

/** The rest of the sample: x_bar <- Ad x_bar + Bd u + Ld e, v <- 0 - H x_bar. */
static inline void {p}_update({p}_state *s) {
    int i;
    {p}_observe(s->x, s->fault, s->y, s->u_last);
    for (i = 0; i < {P}_NU; i++) s->v[i] = 0;
    {p}_sub_cols(s->v, {p}_h, s->x, {P}_NU, {P}_NX);
}

/** {p}_output then {p}_update. */
static inline {p}_status {p}_step({p}_state *s, const {t} *y, {t} *u) {
    {p}_status st = {p}_output(s, y, u);
    {p}_update(s);
    return st;
}
"#;

/// A C99 header for `design` in `form`, all names prefixed by `prefix` (a
/// C identifier): `PREFIX_NX/NY/NU` (and `PREFIX_NM`), `PREFIX_POLICY`,
/// the column-stored `static const` arrays `prefix_ad` .. `prefix_y_max`,
/// the state struct `prefix_state` (zero-initialise to reset), the
/// status struct `prefix_status`, and
/// `static inline prefix_status prefix_step(prefix_state *s, const T *y, T *u)`
/// (the current form also `prefix_output` and `prefix_update`), doing the
/// runtime's arithmetic in the same order: build with `-ffp-contract=off`
/// (and without `-ffast-math`) for results bit-identical to the Rust
/// runtime. Errors as [`DiscreteDesign::form_config`].
pub fn c_header(
    design: &DiscreteDesign,
    prefix: &str,
    scalar: CScalar,
    form: ControllerForm,
) -> Result<String, DesignError> {
    let c = design.form_config(form)?;
    let (nx, ny, nu) = c.sizes();
    let t = match scalar {
        CScalar::Double => "double",
        CScalar::Float => "float",
    };
    let up = prefix.to_ascii_uppercase();
    let policy = match c.policy {
        FaultPolicy::HoldForce => "HOLD_FORCE",
        FaultPolicy::ZeroForce => "ZERO_FORCE",
        FaultPolicy::Predict => "PREDICT",
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* Discrete modal controller exported by modal-core ({form}): observer modes {:?}, sample time {} s.\n \
         * Matrices stored by columns; see the modal_runtime crate docs for the step and its summation order. */\n\
         #ifndef {up}_H\n#define {up}_H\n#include <math.h>\n\n\
         #define {up}_NX {nx}\n#define {up}_NM {}\n#define {up}_NY {ny}\n#define {up}_NU {nu}\n#define {up}_TS {}\n\
         #define {up}_POLICY_HOLD_FORCE 0\n#define {up}_POLICY_ZERO_FORCE 1\n#define {up}_POLICY_PREDICT 2\n\
         #define {up}_POLICY {up}_POLICY_{policy}\n",
        design.modes,
        literal(design.ts),
        nx / 2,
        literal(design.ts)
    );
    let mut array = |name: &str, v: &[f64]| {
        let items: Vec<String> = v.iter().map(|&x| number(x, scalar)).collect();
        let _ = writeln!(
            s,
            "static const {t} {prefix}_{name}[{}] = {{{}}};",
            v.len().max(1),
            items.join(", ")
        );
    };
    let mut named = vec![
        ("ad", &c.ad),
        ("bd", &c.bd),
        ("ld", &c.ld),
        ("cd", &c.cd),
        ("dd", &c.dd),
        ("k", &c.k),
        ("u_min", &c.u_min),
        ("u_max", &c.u_max),
        ("y_min", &c.y_min),
        ("y_max", &c.y_max),
    ];
    if form == ControllerForm::CurrentEstimator {
        named.extend([("g", &c.g), ("h", &c.h)]);
    }
    for (name, v) in named {
        array(name, v);
    }
    let transition = if form == ControllerForm::ModalPredictor {
        MODAL_AD
    } else {
        DENSE_AD
    };
    let step = if form == ControllerForm::CurrentEstimator {
        CURRENT
    } else {
        PREDICTOR
    };
    // The transition goes before its first use in `observe`.
    let (head, tail) = COMMON.split_at(COMMON.find("/* The force").expect("marker"));
    for part in [head, transition, tail, step] {
        s.push_str(&part.replace("{p}", prefix).replace("{P}", &up).replace("{t}", t));
    }
    let _ = writeln!(s, "\n#endif /* {up}_H */");
    Ok(s)
}
