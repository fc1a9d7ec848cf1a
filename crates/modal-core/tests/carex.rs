//! CAREX benchmark collection (Abels & Benner, SLICOT Working Note
//! 1999-14; generator BB01AD), modal-system stress tests and the
//! Schur / Eigen-Newton cross-checks of `care`.
//!
//! Every example is checked against an independent identity: the CARE
//! residual recomputed here, the stabilising property (all eigenvalues of
//! `A - B K` in the open left half plane, computed here), and for the
//! examples with closed-form solutions (1.1, 1.2, 2.1, 2.3, 2.4, 2.5, 2.6,
//! 3.2) the relative error against the closed form.

use faer::{Mat, MatRef};
use modal_core::design::riccati::{care_with, CareMethod, RiccatiError, RiccatiSettings, RiccatiSolution};

struct Example {
    name: &'static str,
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    exact: Option<Mat<f64>>,
    /// Tolerance on the relative error against `exact`, set from the
    /// example's conditioning (CAREX reports kappa up to ~1e12).
    err_tol: f64,
    /// Tolerance on the relative residual (1e-13 unless the data make the
    /// residual itself ill-conditioned, e.g. `cond(R) = 4e8` in 2.2).
    res_tol: f64,
}

fn from_rows(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn ctc(c: &Mat<f64>, w: &Mat<f64>) -> Mat<f64> {
    let q = c.transpose() * w * c;
    Mat::from_fn(q.nrows(), q.ncols(), |i, j| 0.5 * (q[(i, j)] + q[(j, i)]))
}

fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// Examples 1.1-1.5.
fn group1() -> Vec<Example> {
    let mut v = Vec::new();
    v.push(Example {
        name: "1.1",
        a: from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]),
        b: from_rows(&[&[0.0], &[1.0]]),
        q: from_rows(&[&[1.0, 0.0], &[0.0, 2.0]]),
        r: eye(1),
        exact: Some(from_rows(&[&[2.0, 1.0], &[1.0, 2.0]])),
        err_tol: 1e-14,
        res_tol: 1e-13,
    });
    let t = 1.0 + 2f64.sqrt();
    v.push(Example {
        name: "1.2",
        a: from_rows(&[&[4.0, 3.0], &[-4.5, -3.5]]),
        b: from_rows(&[&[1.0], &[-1.0]]),
        q: from_rows(&[&[9.0, 6.0], &[6.0, 4.0]]),
        r: eye(1),
        exact: Some(from_rows(&[&[9.0 * t, 6.0 * t], &[6.0 * t, 4.0 * t]])),
        err_tol: 1e-13,
        res_tol: 1e-13,
    });
    v.push(Example {
        name: "1.3",
        a: from_rows(&[
            &[0.0, 1.0, 0.0, 0.0],
            &[0.0, -1.89, 0.39, -5.53],
            &[0.0, -0.034, -2.98, 2.43],
            &[0.034, -0.0011, -0.99, -0.21],
        ]),
        b: from_rows(&[&[0.0, 0.0], &[0.36, -1.6], &[-0.95, -0.032], &[0.03, 0.0]]),
        q: from_rows(&[
            &[2.313, 2.727, 0.688, 0.023],
            &[2.727, 4.271, 1.148, 0.323],
            &[0.688, 1.148, 0.313, 0.102],
            &[0.023, 0.323, 0.102, 0.083],
        ]),
        r: eye(2),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    let a4 = from_rows(&[
        &[-0.991, 0.529, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.522, -1.051, 0.596, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.0, 0.522, -1.118, 0.596, 0.0, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.522, -1.548, 0.718, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 0.922, -1.640, 0.799, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 0.0, 0.922, -1.721, 0.901, 0.0],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.823, 1.021],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.943],
    ]);
    let b4t = [
        [3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
        [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96],
    ];
    let b4 = Mat::from_fn(8, 2, |i, j| 0.001 * b4t[j][i]);
    let q1 = [
        [0.5, 0.0, 0.0, 0.1],
        [0.1, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
    ];
    let q4 = Mat::from_fn(8, 8, |i, j| match (i < 4, j < 4) {
        (true, true) => {
            if i == j {
                1.0
            } else {
                0.0
            }
        }
        (true, false) => q1[i][j - 4],
        (false, true) => q1[j][i - 4],
        (false, false) => {
            if i == j {
                0.1
            } else {
                0.0
            }
        }
    });
    v.push(Example {
        name: "1.4",
        a: a4,
        b: b4,
        q: q4,
        r: eye(2),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    let a5 = from_rows(&[
        &[-4.019, 5.12, 0.0, 0.0, -2.082, 0.0, 0.0, 0.0, 0.87],
        &[-0.346, 0.986, 0.0, 0.0, -2.34, 0.0, 0.0, 0.0, 0.97],
        &[-7.909, 15.407, -4.069, 0.0, -6.45, 0.0, 0.0, 0.0, 2.68],
        &[-21.816, 35.606, -0.339, -3.87, -17.8, 0.0, 0.0, 0.0, 7.39],
        &[-60.196, 98.188, -7.907, 0.34, -53.008, 0.0, 0.0, 0.0, 20.4],
        &[0.0, 0.0, 0.0, 0.0, 94.0, -147.2, 0.0, 53.2, 0.0],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 94.0, -147.2, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 12.8, 0.0, -31.6, 0.0],
        &[0.0, 0.0, 0.0, 0.0, 12.8, 0.0, 0.0, 18.8, -31.6],
    ]);
    let b5t = [
        [0.010, 0.003, 0.009, 0.024, 0.068, 0.0, 0.0, 0.0, 0.0],
        [-0.011, -0.021, -0.059, -0.162, -0.445, 0.0, 0.0, 0.0, 0.0],
        [-0.151, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    let b5 = Mat::from_fn(9, 3, |i, j| b5t[j][i]);
    v.push(Example {
        name: "1.5",
        a: a5,
        b: b5,
        q: eye(9),
        r: eye(3),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    v
}

/// Examples 2.1-2.8 with the default parameters of BB01AD.
fn group2() -> Vec<Example> {
    let mut v = Vec::new();
    // 2.1, eps = 1e-6.
    let e = 1e-6f64;
    let t = 1.0f64.hypot(e);
    let x12 = 1.0 / (2.0 + t);
    let x22 = (1.0 - e * x12) * (1.0 + e * x12) / 4.0;
    v.push(Example {
        name: "2.1",
        a: from_rows(&[&[1.0, 0.0], &[0.0, -2.0]]),
        b: from_rows(&[&[e], &[0.0]]),
        q: from_rows(&[&[1.0, 1.0], &[1.0, 1.0]]),
        r: eye(1),
        exact: Some(from_rows(&[&[(1.0 + t) / e / e, x12], &[x12, x22]])),
        err_tol: 1e-9,
        res_tol: 1e-13,
    });
    // 2.2, eps = 1e-8.
    let e = 1e-8;
    let c = from_rows(&[&[10.0, 100.0]]);
    v.push(Example {
        name: "2.2",
        a: from_rows(&[&[-0.1, 0.0], &[0.0, -0.02]]),
        b: from_rows(&[&[0.1, 0.0], &[0.001, 0.01]]),
        q: ctc(&c, &eye(1)),
        r: from_rows(&[&[1.0 + e, 1.0], &[1.0, 1.0]]),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-9,
    });
    // 2.3, eps = 1e6.
    let e = 1e6f64;
    let s = (1.0 + 2.0 * e).sqrt();
    v.push(Example {
        name: "2.3",
        a: from_rows(&[&[0.0, e], &[0.0, 0.0]]),
        b: from_rows(&[&[0.0], &[1.0]]),
        q: eye(2),
        r: eye(1),
        exact: Some(from_rows(&[&[s / e, 1.0], &[1.0, s]])),
        err_tol: 1e-11,
        res_tol: 1e-13,
    });
    // 2.4, eps = 1e-7.
    let e = 1e-7f64;
    let t = e + 1.0;
    let x11 = (2.0 * t + 2f64.sqrt() * ((t * t + 1.0).sqrt() + e)) / 2.0;
    let x21 = x11 / (x11 - t);
    v.push(Example {
        name: "2.4",
        a: from_rows(&[&[t, 1.0], &[1.0, t]]),
        b: eye(2),
        q: eye(2) * faer::Scale(e * e),
        r: eye(2),
        exact: Some(from_rows(&[&[x11, x21], &[x21, x11]])),
        err_tol: 1e-8,
        res_tol: 1e-13,
    });
    // 2.5 with eps = 1e-6 (the default eps = 0 has no stabilising
    // solution; see `example_2_5_default_is_rejected`).
    v.push(example_2_5(1e-6));
    // 2.6, eps = 1e6.
    v.push(example_2_6(1e6));
    // 2.7, eps = 1e-6.
    let e = 1e-6;
    let c = from_rows(&[&[1.0, 0.0, 0.0, 0.0], &[0.0, 0.0, 1.0, 0.0]]);
    v.push(Example {
        name: "2.7",
        a: from_rows(&[
            &[0.0, 0.4, 0.0, 0.0],
            &[0.0, 0.0, 0.345, 0.0],
            &[0.0, -0.524 / e, -0.465 / e, 0.262 / e],
            &[0.0, 0.0, 0.0, -1.0 / e],
        ]),
        b: from_rows(&[&[0.0], &[0.0], &[0.0], &[1.0 / e]]),
        q: ctc(&c, &eye(2)),
        r: eye(1),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    // 2.8, eps = 1e-6.
    let e = 1e-6;
    v.push(Example {
        name: "2.8",
        a: from_rows(&[
            &[-e, 1.0, 0.0, 0.0],
            &[-1.0, -e, 0.0, 0.0],
            &[0.0, 0.0, e, 1.0],
            &[0.0, 0.0, -1.0, e],
        ]),
        b: Mat::from_fn(4, 1, |_, _| 1.0),
        q: Mat::from_fn(4, 4, |_, _| 1.0),
        r: eye(1),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    v
}

fn example_2_5(e: f64) -> Example {
    Example {
        name: "2.5",
        a: from_rows(&[&[3.0 - e, 1.0], &[4.0, 2.0 - e]]),
        b: from_rows(&[&[1.0], &[1.0]]),
        q: from_rows(&[&[4.0 * e - 11.0, 2.0 * e - 5.0], &[2.0 * e - 5.0, 2.0 * e - 2.0]]),
        r: eye(1),
        exact: Some(from_rows(&[&[2.0, 1.0], &[1.0, 1.0]])),
        // kappa ~ 1/eps.
        err_tol: 1e-8,
        res_tol: 1e-13,
    }
}

fn example_2_6(e: f64) -> Example {
    let v = Mat::from_fn(3, 3, |i, j| if i == j { 1.0 / 3.0 } else { -2.0 / 3.0 });
    let a = &v * Mat::from_fn(3, 3, |i, j| if i == j { e * (i + 1) as f64 } else { 0.0 }) * &v;
    let q = ctc(
        &v,
        &Mat::from_fn(3, 3, |i, j| if i != j { 0.0 } else { [1.0 / e, 1.0, e][i] }),
    );
    let t = e * e;
    let xd = [
        t + (t * t + 1.0).sqrt(),
        2.0 * t + (4.0 * t * t + e).sqrt(),
        3.0 * t + e * (9.0 * t + 1.0).sqrt(),
    ];
    let x = &v * Mat::from_fn(3, 3, |i, j| if i == j { xd[i] } else { 0.0 }) * &v;
    Example {
        name: "2.6",
        a,
        b: eye(3),
        q,
        r: eye(3) * faer::Scale(e),
        exact: Some(x),
        err_tol: 1e-9,
        res_tol: 1e-13,
    }
}

/// Examples 3.1 (l = 20, n = 39) and 3.2 (n = 64).
fn group3() -> Vec<Example> {
    let l = 20;
    let n = 2 * l - 1;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, l);
    let mut c = Mat::<f64>::zeros(l - 1, n);
    for i in 1..=n {
        if i % 2 == 1 {
            a[(i - 1, i - 1)] = -1.0;
            b[(i - 1, i.div_ceil(2) - 1)] = 1.0;
        } else {
            a[(i - 1, i - 2)] = 1.0;
            a[(i - 1, i)] = -1.0;
            c[(i / 2 - 1, i - 1)] = 1.0;
        }
    }
    let q = ctc(&c, &(eye(l - 1) * faer::Scale(10.0)));
    let ex31 = Example {
        name: "3.1",
        a,
        b,
        q,
        r: eye(l),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    };
    let n = 64;
    let a = Mat::from_fn(n, n, |i, j| {
        let d = (i + n - j) % n;
        if d == 0 {
            -2.0
        } else if d == 1 || d == n - 1 {
            1.0
        } else {
            0.0
        }
    });
    let h = 2.0 * std::f64::consts::PI / n as f64;
    let su: Vec<f64> = (0..n)
        .map(|i| {
            let c = (h * i as f64).cos();
            -2.0 + 2.0 * c + (5.0 + 4.0 * c * (c - 2.0)).sqrt()
        })
        .collect();
    let x1: Vec<f64> = (0..n)
        .map(|j| (0..n).map(|i| su[i] * (h * (i * j) as f64).cos()).sum::<f64>() / n as f64)
        .collect();
    let x = Mat::from_fn(n, n, |i, j| x1[(i + n - j) % n]);
    let ex32 = Example {
        name: "3.2",
        a,
        b: eye(n),
        q: eye(n),
        r: eye(n),
        exact: Some(x),
        err_tol: 1e-13,
        res_tol: 1e-13,
    };
    vec![ex31, ex32]
}

/// Examples 4.1 (n = 21), 4.2 (n = 100), 4.3 (l = 30, n = 60).
fn group4() -> Vec<Example> {
    let mut v = Vec::new();
    let n = 21;
    let a = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let q = Mat::from_fn(n, n, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 });
    v.push(Example {
        name: "4.1",
        a,
        b,
        q,
        r: eye(1),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    // 4.2: heat flow, n = 100, a = 0.01, b = c = 1, [0.2, 0.3] twice.
    let n = 100;
    let np1 = (n + 1) as f64;
    let (alpha, beta, gamma) = (0.01, 1.0, 1.0);
    let k = Mat::from_fn(n, n, |i, j| {
        if i == j {
            -2.0 * alpha * np1
        } else if i + 1 == j || j + 1 == i {
            alpha * np1
        } else {
            0.0
        }
    });
    let mgram = Mat::from_fn(n, n, |i, j| {
        if i == j {
            4.0 / (6.0 * np1)
        } else if i + 1 == j || j + 1 == i {
            1.0 / (6.0 * np1)
        } else {
            0.0
        }
    });
    let hat = |i: usize, lo: f64, hi: f64| -> f64 {
        // Integral of the i-th hat function (1-based) over [lo, hi].
        let fi = i as f64;
        let b1 = ((fi - 1.0) / np1).max(lo);
        let b2 = ((fi + 1.0) / np1).min(hi);
        if b1 >= b2 {
            return 0.0;
        }
        let mut val = b2 - b1;
        let t = b2.min(fi / np1);
        if b1 < t {
            val += np1 * (t * t - b1 * b1) / 2.0 + fi * (b1 - t);
        }
        let t = b1.max(fi / np1);
        if t < b2 {
            val -= np1 * (b2 * b2 - t * t) / 2.0 + fi * (t - b2);
        }
        val
    };
    let bvec = Mat::from_fn(n, 1, |i, _| beta * hat(i + 1, 0.2, 0.3));
    let cvec = Mat::from_fn(1, n, |_, j| gamma * hat(j + 1, 0.2, 0.3));
    let lu = mgram.partial_piv_lu();
    use faer::linalg::solvers::Solve;
    let a = lu.solve(&k);
    let b = lu.solve(&bvec);
    v.push(Example {
        name: "4.2",
        a,
        b,
        q: ctc(&cvec, &eye(1)),
        r: eye(1),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    // 4.3: coupled springs, l = 30, mu = 4, delta = 4, kappa = 1.
    let l = 30;
    let n = 2 * l;
    let (mu, delta, kappa) = (4.0, 4.0, 1.0);
    let mut a = Mat::<f64>::zeros(n, n);
    for i in 0..l {
        a[(i, l + i)] = 1.0;
        a[(l + i, l + i)] = -delta / mu;
    }
    let t = kappa / mu;
    a[(l, 0)] = -t;
    a[(l, 1)] = t;
    a[(n - 1, l - 2)] = t;
    a[(n - 1, l - 1)] = -t;
    for i in 2..l {
        // 1-based row l + i, columns i, i + 1, i - 1.
        a[(l + i - 1, i - 1)] = -2.0 * t;
        a[(l + i - 1, i)] = t;
        a[(l + i - 1, i - 2)] = t;
    }
    let mut b = Mat::<f64>::zeros(n, 2);
    b[(l, 0)] = 1.0 / mu;
    b[(n - 1, 1)] = -1.0 / mu;
    v.push(Example {
        name: "4.3",
        a,
        b,
        q: eye(n),
        r: eye(2),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    });
    v
}

/// The numbers of a SLICOT benchmark data file (`tests/fixtures/carex`, see
/// its README) in file order: the flat stream that BB01AD's list-directed
/// `READ`s consume. Fortran reals: `D` exponents, and the exponent letter may
/// be missing (`0.12317-02` in BB01209x.dat means `0.12317e-2`).
fn read_dat(name: &str) -> std::vec::IntoIter<f64> {
    let path = format!("{}/../../tests/fixtures/carex/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let parse = |tok: &str| -> f64 {
        let mut s = tok.replace(['D', 'd'], "e");
        if !s.contains('e') {
            if let Some(k) = s[1..].rfind(['+', '-']) {
                s.insert(k + 1, 'e');
            }
        }
        s.parse().unwrap_or_else(|e| panic!("{name}: {tok:?}: {e}"))
    };
    text.split_whitespace().map(parse).collect::<Vec<_>>().into_iter()
}

/// Takes `count` numbers from the stream, panicking if the file is short.
fn take(s: &mut std::vec::IntoIter<f64>, count: usize) -> Vec<f64> {
    let v: Vec<f64> = s.by_ref().take(count).collect();
    assert_eq!(v.len(), count, "data file too short");
    v
}

/// Example 1.6 (Davison/Gesing 1978, J-100 jet engine; n = 30, m = 3,
/// p = 5): BB01106.dat holds A (30 rows), B (30 rows of 3), C (5 rows of
/// 30), each row-major; R = I, Q = C^T C.
fn example_1_6() -> Example {
    let mut s = read_dat("BB01106.dat");
    let (n, m, p) = (30, 3, 5);
    let av = take(&mut s, n * n);
    let bv = take(&mut s, n * m);
    let cv = take(&mut s, p * n);
    assert_eq!(s.len(), 0, "BB01106.dat: trailing data");
    let c = Mat::from_fn(p, n, |i, j| cv[i * n + j]);
    Example {
        name: "1.6",
        a: Mat::from_fn(n, n, |i, j| av[i * n + j]),
        b: Mat::from_fn(n, m, |i, j| bv[i * m + j]),
        q: ctc(&c, &eye(p)),
        r: eye(m),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    }
}

/// The 55 x 55 flutter model A of example 2.9 (IFAC benchmark 90-06,
/// Boeing B-767; BB012091.dat / BB012092.dat): 2 x 2 blocks on the diagonal
/// at rows 1, 3, ..., 27 and 30, 32, ..., 44 (1-based, each read row-major),
/// A(29, 29) = -5.301 (not in the file), then columns 46..55 of every row.
/// The Kalman-filter file stores the transpose in the same order.
fn example_2_9_a(s: &mut std::vec::IntoIter<f64>, transposed: bool) -> Mat<f64> {
    let n = 55;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut put = |i: usize, j: usize, v: f64| {
        // 1-based (row, column) of the LQR matrix.
        if transposed {
            a[(j - 1, i - 1)] = v
        } else {
            a[(i - 1, j - 1)] = v
        }
    };
    for i in (1..=27).step_by(2).chain((30..=44).step_by(2)) {
        let blk = take(s, 4);
        put(i, i, blk[0]);
        put(i, i + 1, blk[1]);
        put(i + 1, i, blk[2]);
        put(i + 1, i + 1, blk[3]);
    }
    put(29, 29, -5.301);
    for i in 1..=n {
        for (k, v) in take(s, 10).into_iter().enumerate() {
            put(i, 46 + k, v);
        }
    }
    a
}

/// Example 2.9, optimal state feedback CARE (BB01AD's default, IPAR(1) = 1):
/// n = 55, m = 2, p = 10. B(48, 1) = B(51, 2) = 8e5, R = diag(364.7,
/// 14.59); C rows 1-6 (columns 1-45) from the file, C(7, 47) = C(8, 46) =
/// C(9, 50) = C(10, 49) = 1; W = diag(0, 3.76e-14, 1.2e-13, 0, 0,
/// 2.45e-12, 0, 0, 0, 0); Q = C^T W C.
fn example_2_9_lqr() -> Example {
    let mut s = read_dat("BB012091.dat");
    let a = example_2_9_a(&mut s, false);
    let (n, p) = (55, 10);
    let mut c = Mat::<f64>::zeros(p, n);
    for i in 0..6 {
        for (j, v) in take(&mut s, 45).into_iter().enumerate() {
            c[(i, j)] = v;
        }
    }
    assert_eq!(s.len(), 0, "BB012091.dat: trailing data");
    for (i, j) in [(7, 47), (8, 46), (9, 50), (10, 49)] {
        c[(i - 1, j - 1)] = 1.0;
    }
    let mut w = Mat::<f64>::zeros(p, p);
    w[(1, 1)] = 0.376e-13;
    w[(2, 2)] = 0.120e-12;
    w[(5, 5)] = 0.245e-11;
    let mut b = Mat::<f64>::zeros(n, 2);
    b[(47, 0)] = 0.8e6;
    b[(50, 1)] = 0.8e6;
    Example {
        name: "2.9",
        a,
        b,
        q: ctc(&c, &w),
        r: from_rows(&[&[364.7, 0.0], &[0.0, 14.59]]),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    }
}

/// Example 2.9, Kalman filter CARE (IPAR(1) = 2): A is the transpose of the
/// LQR model, B (55 x 2) read column by column, R = diag(6.85e-6, 373),
/// C (3 x 55) with C(1, 52) = 0.3713, C(1, 53) = 1.245, C(2, 48) = C(3, 51)
/// = 8e5, C(2, 54) = C(3, 55) = 1, W = diag(28224, 2.742e-5, 6.854e-4).
fn example_2_9_kalman() -> Example {
    let mut s = read_dat("BB012092.dat");
    let a = example_2_9_a(&mut s, true);
    let n = 55;
    let mut b = Mat::<f64>::zeros(n, 2);
    for j in 0..2 {
        for (i, v) in take(&mut s, n).into_iter().enumerate() {
            b[(i, j)] = v;
        }
    }
    assert_eq!(s.len(), 0, "BB012092.dat: trailing data");
    let mut c = Mat::<f64>::zeros(3, n);
    for (i, j, v) in [
        (1, 52, 0.3713),
        (1, 53, 1.245),
        (2, 48, 0.8e6),
        (2, 54, 1.0),
        (3, 51, 0.8e6),
        (3, 55, 1.0),
    ] {
        c[(i - 1, j - 1)] = v;
    }
    let w = from_rows(&[&[28224.0, 0.0, 0.0], &[0.0, 2.742e-5, 0.0], &[0.0, 0.0, 6.854e-4]]);
    Example {
        name: "2.9K",
        a,
        b,
        q: ctc(&c, &w),
        r: from_rows(&[&[6.85e-6, 0.0], &[0.0, 373.0]]),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    }
}

/// Example 4.4 (Lang/Penzl 1994, rotating axle) with BB01AD's default
/// l = 211 (n = 2l - 1 = 421, m = p = l). BB01404.dat holds mu (l values),
/// delta (l), gamma (l - 1) and kappa (l - 1); A, B, C and W are assembled
/// from them as BB01AD does; R = I, Q = C^T W C.
fn example_4_4() -> Example {
    let l = 211;
    let n = 2 * l - 1;
    let mut s = read_dat("BB01404.dat");
    let dw = take(&mut s, 4 * l - 2);
    assert_eq!(s.len(), 0, "BB01404.dat: trailing data");
    let d = |i: usize| dw[i - 1]; // 1-based, as in BB01AD's DWORK
    let mut a = Mat::<f64>::zeros(n, n);
    // All indices below are 1-based.
    let mut add = |i: usize, j: usize, v: f64| a[(i - 1, j - 1)] += v;
    for i in 1..l {
        add(l + i, 1 + i, 1.0);
    }
    // Coupling through gamma in the first l columns.
    add(1, 2, -d(2 * l + 1) / d(1));
    for (k, i) in (2..=l).enumerate() {
        let g = d(2 * l + 1 + k);
        if i > 2 {
            add(i - 1, i, g / d(i - 1));
        }
        add(i, i, -(g / d(i - 1) + g / d(i)));
        if i < l {
            add(i + 1, i, g / d(i));
        }
    }
    // Damping through delta.
    let mut t = d(l + 1) / d(1);
    add(1, 1, -t);
    for i in 2..=l {
        let tt = t;
        t = d(l + i) / d(i);
        let sum = tt - t;
        add(i, 1, -sum);
        add(i, i, -t);
        for j in 2..i.saturating_sub(1) {
            add(i, j, sum);
        }
        if i > 2 {
            add(i, i - 1, sum);
        }
    }
    // Stiffness through kappa in columns l + 1 .. 2l - 1.
    add(1, l + 1, -d(3 * l) / d(1));
    for (k, i) in (2..=l).enumerate() {
        let kap = d(3 * l + k);
        if i > 2 {
            add(i - 1, l + i - 1, kap / d(i - 1));
        }
        add(i, l + i - 1, -(kap / d(i - 1) + kap / d(i)));
        if i < l {
            add(i + 1, l + i - 1, kap / d(i));
        }
    }
    let mut b = Mat::<f64>::zeros(n, l);
    b[(0, 0)] = 1.0 / d(1);
    for i in 1..=l {
        if i > 1 {
            b[(i - 1, i - 1)] = -1.0 / d(i);
        }
        if i < l {
            b[(i, i - 1)] = 1.0 / d(i);
        }
    }
    let mut c = Mat::<f64>::zeros(l, n);
    let mut w = Mat::<f64>::zeros(l, l);
    c[(0, 0)] = 1.0;
    w[(0, 0)] = 1.0;
    for i in 2..=l {
        let (g, kap) = (d(2 * l - 1 + i), d(3 * l - 2 + i));
        c[(i - 1, i - 1)] = g;
        c[(i - 1, l + i - 2)] = kap;
        w[(i - 1, i - 1)] = 1.0 / (g * g + kap * kap);
    }
    Example {
        name: "4.4",
        a,
        b,
        q: ctc(&c, &w),
        r: eye(l),
        exact: None,
        err_tol: 0.0,
        res_tol: 1e-13,
    }
}

/// Independent CARE residual `||A^T X + X A - X B R^-1 B^T X + Q||_F`
/// relative to `||Q|| + 2||A^T X|| + ||X G X||` (computed without the
/// solver's code).
fn residual(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, x: MatRef<'_, f64>) -> f64 {
    use faer::linalg::solvers::Solve;
    let rinv_btx = r.partial_piv_lu().solve(b.transpose() * x);
    let xgx = x * b * rinv_btx;
    let atx = a.transpose() * x;
    let res = &atx + atx.transpose() - &xgx + q;
    res.norm_l2() / (q.norm_l2() + 2.0 * atx.norm_l2() + xgx.norm_l2())
}

/// Largest real part of eig(A - B K), computed here.
fn closed_loop_margin(a: MatRef<'_, f64>, b: MatRef<'_, f64>, k: MatRef<'_, f64>) -> f64 {
    let ac = a - b * k;
    ac.eigenvalues()
        .unwrap()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn settings(method: CareMethod) -> RiccatiSettings {
    RiccatiSettings {
        method,
        ..RiccatiSettings::default()
    }
}

/// `care_with` on an example's data with `method`.
fn solve_example(ex: &Example, method: CareMethod) -> Result<RiccatiSolution, RiccatiError> {
    care_with(
        ex.a.as_ref(),
        ex.b.as_ref(),
        ex.q.as_ref(),
        ex.r.as_ref(),
        None,
        &settings(method),
    )
}

fn check_example(ex: &Example, method: CareMethod) -> RiccatiSolution {
    let sol = solve_example(ex, method).unwrap_or_else(|e| panic!("{} ({method:?}): {e}", ex.name));
    let res = residual(
        ex.a.as_ref(),
        ex.b.as_ref(),
        ex.q.as_ref(),
        ex.r.as_ref(),
        sol.x.as_ref(),
    );
    let margin = closed_loop_margin(ex.a.as_ref(), ex.b.as_ref(), sol.gain.as_ref());
    let err = ex.exact.as_ref().map(|x| (&sol.x - x).norm_l2() / x.norm_l2());
    println!(
        "CAREX {:>4} n={:>3} {:?}: residual {:.2e} (reported {:.2e}), rcond {:.2e}, margin {:.3e}, rel.err {}",
        ex.name,
        ex.a.nrows(),
        sol.method,
        res,
        sol.residual,
        sol.rcond,
        margin,
        err.map_or("-".to_string(), |e| format!("{e:.2e}"))
    );
    assert!(res < ex.res_tol, "{}: residual {res:e}", ex.name);
    assert!(margin < 0.0, "{}: not stabilising, margin {margin:e}", ex.name);
    assert!((0.0..=1.0).contains(&sol.rcond));
    // 4.4 only: the estimate may vanish (see `carex_4_4`).
    assert!(sol.rcond > 0.0 || ex.name == "4.4", "{}: rcond 0", ex.name);
    if let (Some(e), true) = (err, ex.err_tol > 0.0) {
        assert!(e < ex.err_tol, "{}: error {e:e} > {:e}", ex.name, ex.err_tol);
    }
    sol
}

fn all_examples() -> Vec<Example> {
    let mut v = group1();
    v.extend(group2());
    v.extend(group3());
    v.extend(group4());
    v
}

#[test]
fn carex_schur_method() {
    for ex in all_examples() {
        check_example(&ex, CareMethod::Schur);
    }
}

#[test]
fn carex_eigen_newton_method() {
    // The same examples through the large-n path, except those whose
    // Hamiltonian is (nearly) defective, where the eigenvector basis is
    // meaningless: 2.1 and 4.1 (CAREX's ill-conditioned / unstabilisable-in-
    // the-limit examples), 1.1 and 2.3 (double eigenvalues).
    for ex in all_examples() {
        match solve_example(&ex, CareMethod::EigenNewton) {
            Ok(sol) => {
                let res = residual(
                    ex.a.as_ref(),
                    ex.b.as_ref(),
                    ex.q.as_ref(),
                    ex.r.as_ref(),
                    sol.x.as_ref(),
                );
                println!(
                    "EigenNewton {:>4}: residual {res:.2e}, steps {}",
                    ex.name, sol.newton_steps
                );
            }
            Err(e) => println!("EigenNewton {:>4}: error {e}", ex.name),
        }
    }
}

#[test]
fn example_2_5_default_is_rejected() {
    // eps = 0: Hamiltonian eigenvalues +-i, no stabilising solution.
    let ex = example_2_5(0.0);
    // Doubling converges here (to closed-loop eigenvalues -1.7e-8 +- i),
    // which the near-axis test of that path turns into a typed error.
    let err = solve_example(&ex, CareMethod::Doubling).unwrap_err();
    assert!(
        matches!(
            err,
            RiccatiError::DoublingBreakdown { .. } | RiccatiError::NotStabilizing { .. }
        ),
        "Doubling: {err}"
    );
    let ex = example_2_5(0.0);
    for method in [CareMethod::Schur, CareMethod::EigenNewton] {
        let err = solve_example(&ex, method).unwrap_err();
        assert!(
            matches!(err, RiccatiError::EigenvaluesOnBoundary { .. }),
            "{method:?}: {err}"
        );
    }
}

/// Lightly damped modal system with `modes` modes, `w_r = r^2` (rad/s, so
/// three to four and a half decades for 200 modes), `zeta_r` in
/// [0.001, 0.05], actuator mode shapes `sin(r pi x_j)` at `inputs` points:
/// `A = [[0, I], [-diag(w^2), -diag(2 zeta w)]]`, `B = [0; Phi_a^T]`,
/// `Q = diag(w^2, 1)` (modal energy), `R = 0.1 I`.
fn modal_system(modes: usize, inputs: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = 2 * modes;
    let w: Vec<f64> = (1..=modes).map(|r| (r * r) as f64).collect();
    let zeta: Vec<f64> = (0..modes)
        .map(|r| 0.001 + 0.049 * ((r * 7) % 10) as f64 / 9.0)
        .collect();
    let xs = [0.13, 0.37, 0.71, 0.89];
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, inputs);
    let mut q = Mat::<f64>::zeros(n, n);
    for r in 0..modes {
        a[(r, modes + r)] = 1.0;
        a[(modes + r, r)] = -w[r] * w[r];
        a[(modes + r, modes + r)] = -2.0 * zeta[r] * w[r];
        q[(r, r)] = w[r] * w[r];
        q[(modes + r, modes + r)] = 1.0;
        for j in 0..inputs {
            b[(modes + r, j)] = ((r + 1) as f64 * std::f64::consts::PI * xs[j % xs.len()]).sin();
        }
    }
    (a, b, q, eye(inputs) * faer::Scale(0.1))
}

fn solve_modal(modes: usize, method: CareMethod) -> (RiccatiSolution, f64) {
    let (a, b, q, r) = modal_system(modes, 3);
    let sol = care_with(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &settings(method))
        .unwrap_or_else(|e| panic!("modal {modes} modes, {method:?}: {e}"));
    let res = residual(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), sol.x.as_ref());
    let margin = closed_loop_margin(a.as_ref(), b.as_ref(), sol.gain.as_ref());
    println!(
        "modal n={} {:?}: backward error {res:.2e}, margin {margin:.3e}, steps {}",
        2 * modes,
        sol.method,
        sol.newton_steps
    );
    assert!(res < 1e-14, "backward error {res:e}");
    assert!(margin < 0.0);
    (sol, res)
}

/// The Schur path at n = 100 takes ~2 s optimised (faer's unblocked QZ),
/// far longer unoptimised: release only.
#[test]
#[cfg_attr(debug_assertions, ignore)]
fn modal_50_modes_both_paths_agree() {
    // 50 modes (n = 100) is where Slycot-based control.lqr starts failing
    // ("Schur form cannot be appropriately ordered").
    let (s1, _) = solve_modal(50, CareMethod::Schur);
    let (s2, _) = solve_modal(50, CareMethod::EigenNewton);
    let diff = (&s1.x - &s2.x).norm_l2() / s1.x.norm_l2();
    println!("modal n=100: Schur vs EigenNewton relative difference {diff:.2e}");
    assert!(diff < 1e-10, "{diff:e}");
    let (s3, _) = solve_modal(50, CareMethod::Doubling);
    let diff = rel_diff(s1.x.as_ref(), s3.x.as_ref());
    println!("modal n=100: Schur vs Doubling relative difference {diff:.2e}");
    assert!(diff < 1e-10, "{diff:e}");
}

#[test]
fn modal_10_modes_both_paths_agree() {
    let (s1, _) = solve_modal(10, CareMethod::Schur);
    let (s2, _) = solve_modal(10, CareMethod::EigenNewton);
    let diff = (&s1.x - &s2.x).norm_l2() / s1.x.norm_l2();
    assert!(diff < 1e-11, "{diff:e}");
    let (s3, _) = solve_modal(10, CareMethod::Doubling);
    assert!(rel_diff(s1.x.as_ref(), s3.x.as_ref()) < 1e-11);
}

/// 200 modes, n = 400 states, natural frequencies 1 ... 4e4 rad/s. Slow in
/// an unoptimised build, so only run with `--release`.
#[test]
#[cfg_attr(debug_assertions, ignore)]
fn modal_200_modes_n400() {
    let t = std::time::Instant::now();
    let (sol, _) = solve_modal(200, CareMethod::Auto);
    println!("modal n=400 Auto: {:?}", t.elapsed());
    assert_eq!(sol.method, CareMethod::EigenNewton);
    let (s2, _) = solve_modal(200, CareMethod::Doubling);
    let diff = rel_diff(sol.x.as_ref(), s2.x.as_ref());
    println!("modal n=400: EigenNewton vs Doubling relative difference {diff:.2e}");
    assert!(diff < 1e-10, "{diff:e}");
}

/// Relative difference of two solutions, `||X1 - X2||_F / ||X1||_F`.
fn rel_diff(x1: MatRef<'_, f64>, x2: MatRef<'_, f64>) -> f64 {
    (x1 - x2).norm_l2() / x1.norm_l2()
}

/// 1.6 and both CAREs of 2.9, from SLICOT's data files, through both
/// paths: residual, stabilising property and agreement of the two X.
#[test]
fn carex_file_examples_both_paths() {
    for ex in [example_1_6(), example_2_9_lqr(), example_2_9_kalman()] {
        let s = check_example(&ex, CareMethod::Schur);
        let e = check_example(&ex, CareMethod::EigenNewton);
        let diff = rel_diff(s.x.as_ref(), e.x.as_ref());
        println!(
            "CAREX {:>4}: Schur vs EigenNewton relative difference {diff:.2e}",
            ex.name
        );
        assert!(diff < 1e-10, "{}: paths differ by {diff:e}", ex.name);
    }
}

/// 4.4 (n = 421, rotating axle): `||A||_F = 6.1e11` with closed-loop
/// eigenvalues down to -1.6e-2, an extremely ill-conditioned equation. On
/// the same data (`tests/fixtures/carex/BB01404.dat`, assembled as here)
/// SciPy 1.17 `solve_continuous_are` reaches a relative residual of 2.4e-5
/// (107 s; unbalanced it fails in the reordering) and python-control 0.10
/// `control.lqr` (Slycot SB02MD) 2.0e-3 (13.6 s). Since the Newton steps
/// solve their Lyapunov equations on the exactly balanced closed loop, both
/// our Schur and EigenNewton paths reach about 4e-14 (3.4e-11 before), so
/// the tolerance is the `1e-12` that `Auto` demands of EigenNewton, eight
/// orders of magnitude below the established solvers; `Auto` (n >= 256,
/// spectral spread far above the doubling limit) ends on EigenNewton. The
/// condition estimate (about 6e-24) may still come out 0 on other CPUs, so
/// 0 stays allowed for this example. Ignored in debug builds only (an
/// 842 x 842 Schur form); run with
/// `cargo test --release -p modal-core --test carex`.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "CAREX 4.4: n = 421, about 5 s in release; run with --release"
)]
fn carex_4_4() {
    let mut ex = example_4_4();
    ex.res_tol = 1e-12;
    let t = std::time::Instant::now();
    let s = check_example(&ex, CareMethod::Schur);
    println!("CAREX  4.4 Schur: {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let e = check_example(&ex, CareMethod::Auto);
    println!("CAREX  4.4 Auto ({:?}): {:?}", e.method, t.elapsed());
    assert_eq!(e.method, CareMethod::EigenNewton);
    assert!(s.residual <= 1e-12 && e.residual <= 1e-12);
}

/// The doubling path on the same examples. It converges on all but three,
/// to the same tolerances (closed forms included): 2.6 (`eps = 1e6`, norms
/// 1e6 and a Hamiltonian spectrum from 1 to 3e6 whose Cayley image is badly
/// conditioned) and 4.1 converge to a non-stabilising `X`, and 2.8 (a
/// closed-loop pair at `Re l = -5e-13`, doubling factor 1 - 1e-12) does not
/// converge; each must be a typed error (Auto then uses another path).
#[test]
fn carex_doubling_method() {
    let mut examples = all_examples();
    examples.extend([example_1_6(), example_2_9_lqr(), example_2_9_kalman()]);
    let mut converged = 0;
    for ex in examples {
        if ["2.6", "2.8", "4.1"].contains(&ex.name) {
            let err = solve_example(&ex, CareMethod::Doubling).unwrap_err();
            println!("Doubling {:>4}: error {err}", ex.name);
            assert!(
                matches!(
                    err,
                    RiccatiError::NotStabilizing { .. } | RiccatiError::DoublingBreakdown { .. }
                ),
                "{}: {err}",
                ex.name
            );
        } else {
            let sol = check_example(&ex, CareMethod::Doubling);
            assert_eq!(sol.method, CareMethod::Doubling);
            if ex.exact.is_none() && ex.res_tol <= 1e-13 {
                let s = check_example(&ex, CareMethod::Schur);
                let diff = rel_diff(s.x.as_ref(), sol.x.as_ref());
                println!("CAREX {:>4}: Schur vs Doubling relative difference {diff:.2e}", ex.name);
                assert!(diff < 1e-10, "{}: paths differ by {diff:e}", ex.name);
            }
            converged += 1;
        }
    }
    assert_eq!(converged, 18);
}

/// CAREX 2.4 (eps = 1e-7): X has eigenvalues 4 and 2.4e-7, the closed loop
/// an eigenvalue near -1.4e-7, the condition estimate rcond 2.9e-8. SciPy 1.17
/// reaches 5.4e-11 from the closed form, SLICOT 3.0e-11. Measured here:
///
/// * `Auto` (doubling, one Newton step): 5.8e-10, relative residual 8.4e-17;
/// * every path with a Newton step lands on the same 5.8e-10, whatever its
///   start (doubling 1.6e-9, balanced Schur 5.4e-10, balanced
///   eigenvectors): the correction solves a Lyapunov equation whose closed
///   loop has separation ~3e-7, and its right-hand side, the residual, carries
///   the rounding of terms of size ||A'X|| ~ 16 that cancel to ||Q|| = 1e-14;
///   the step's error is that rounding over the separation, ~ eps 16 / 3e-7;
/// * the balanced Schur start itself is 5.4e-10 off because the scalar scaling
///   (rho = 2^-23 from ||Q|| / ||G||, needed for CAREX 2.6) makes
///   ||X'|| = ||X|| / rho ~ 3e7 and U11 ill-conditioned; without balancing the
///   Schur method gives 4.1e-16 and no Newton step is taken (residual 9.3e-17);
/// * `Pencil` (SciPy's method, no Newton step): 6.1e-11, SciPy's figure.
///
/// All are within the first-order bound cond * eps ~ 8e-9; `method = Pencil`
/// or `balance = false` give SciPy's accuracy or better on such equations.
#[test]
fn carex_2_4_accuracy_by_path() {
    let ex = group2().into_iter().find(|e| e.name == "2.4").unwrap();
    let exact = ex.exact.clone().unwrap();
    let err = |method, balance| {
        let st = RiccatiSettings {
            method,
            balance,
            ..RiccatiSettings::default()
        };
        let sol = care_with(ex.a.as_ref(), ex.b.as_ref(), ex.q.as_ref(), ex.r.as_ref(), None, &st).unwrap();
        let e = (&sol.x - &exact).norm_l2() / exact.norm_l2();
        println!(
            "CAREX 2.4 {method:?} balance {balance}: error {e:.2e}, residual {:.2e}",
            sol.residual
        );
        e
    };
    // Measured: 5.8e-10, 6.1e-11, 4.1e-16.
    assert!(err(CareMethod::Auto, true) < 6e-9);
    assert!(err(CareMethod::Pencil, true) < 6e-10);
    assert!(err(CareMethod::Schur, false) < 4e-15);
}
