//! A [`RobustProblem`] as self-contained bytes (JSON; every float as its
//! IEEE-754 bit pattern, so a problem read back computes the same bits),
//! for spreading samples over processes or machines.

use super::loops::{Kind, LoopController, PlantParameters};
use super::uncertainty::{Distribution, DistributionKind, Param, Uncertainty};
use super::{RobustError, RobustOptions, RobustProblem, SampledController};
use crate::plant::Quantity;
use faer::{c64, Mat};
use serde_json::{json, Value};

fn bits(v: &[f64]) -> Value {
    Value::from(v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>())
}

fn mat(m: &Mat<f64>) -> Value {
    let flat: Vec<f64> = (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect();
    json!({"rows": m.nrows(), "cols": m.ncols(), "data": bits(&flat)})
}

fn param(p: &Param) -> Value {
    let kind = p.distribution.kind().as_str();
    match p.distribution {
        Distribution::Uniform => json!({"bound": p.bound.to_bits(), "distribution": kind}),
        Distribution::Normal { sigma } => {
            json!({"bound": p.bound.to_bits(), "distribution": kind, "sigma": sigma.to_bits()})
        }
    }
}

impl RobustProblem {
    /// The problem as bytes ([`from_bytes`](Self::from_bytes) reads them).
    pub fn to_bytes(&self) -> Vec<u8> {
        let p = &self.nominal;
        let c = &self.controller;
        let kind = match &c.kind {
            Kind::StateFeedback => json!("state_feedback"),
            Kind::Dynamic { a, b, c, poles } => {
                let re: Vec<f64> = poles.iter().map(|z| z.re).collect();
                let im: Vec<f64> = poles.iter().map(|z| z.im).collect();
                json!({"a": mat(a), "b": mat(b), "c": mat(c), "poles_re": bits(&re), "poles_im": bits(&im)})
            }
        };
        let u = &self.uncertainty;
        let o = &self.options;
        let sampled = match &self.sampled {
            None => Value::Null,
            Some(s) => json!({"ts": s.ts.to_bits(), "a": mat(&s.a), "b": mat(&s.b), "l": mat(&s.l), "k": mat(&s.k)}),
        };
        let v = json!({
            "format": "modalspace-robust-1",
            "plant": {
                "mode_numbers": p.mode_numbers, "omega": bits(&p.omega), "zeta": bits(&p.zeta),
                "phi_a": bits(&p.phi_a), "phi_w": bits(&p.phi_w), "phi_s": bits(&p.phi_s),
                "quantities": p.quantities.iter().map(|q| q.as_str()).collect::<Vec<_>>(),
                "na": p.na, "nw": p.nw, "ns": p.ns,
            },
            "controller": {"state_modes": c.state_modes, "k": mat(&c.k), "filtered": c.filtered, "kind": kind},
            "controlled": self.controlled,
            "uncertainty": [param(&u.frequency), param(&u.damping), param(&u.actuator_shape), param(&u.sensor_shape),
                            param(&u.actuator_gain), param(&u.sensor_gain), param(&u.delay_s)],
            "options": {
                "shift_range": [o.shift_range.0.to_bits(), o.shift_range.1.to_bits()],
                "disturbance": o.disturbance, "sensor": o.sensor, "peak_band": o.peak_band.to_bits(),
                "reductions": o.reductions, "threads": o.threads, "worst_case_evaluations": o.worst_case_evaluations,
            },
            "sampled": sampled,
        });
        serde_json::to_vec(&v).unwrap_or_default()
    }

    /// Reads bytes written by [`to_bytes`](Self::to_bytes).
    pub fn from_bytes(data: &[u8]) -> Result<Self, RobustError> {
        let v: Value = serde_json::from_slice(data).map_err(|e| RobustError::Data(e.to_string()))?;
        let r = Reader;
        if v["format"] != "modalspace-robust-1" {
            return Err(RobustError::Data("not a modalspace robustness problem".into()));
        }
        let p = &v["plant"];
        let quantities = p["quantities"]
            .as_array()
            .ok_or_else(|| RobustError::Data("quantities".into()))?
            .iter()
            .map(|q| {
                q.as_str()
                    .unwrap_or("")
                    .parse::<Quantity>()
                    .map_err(|e| RobustError::Data(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let nominal = PlantParameters {
            mode_numbers: r.u32s(&p["mode_numbers"])?,
            omega: r.floats(&p["omega"])?,
            zeta: r.floats(&p["zeta"])?,
            phi_a: r.floats(&p["phi_a"])?,
            phi_w: r.floats(&p["phi_w"])?,
            phi_s: r.floats(&p["phi_s"])?,
            quantities,
            na: r.usize(&p["na"])?,
            nw: r.usize(&p["nw"])?,
            ns: r.usize(&p["ns"])?,
        };
        let m = nominal.omega.len();
        if nominal.mode_numbers.len() != m
            || nominal.zeta.len() != m
            || nominal.phi_a.len() != m * nominal.na
            || nominal.phi_w.len() != m * nominal.nw
            || nominal.phi_s.len() != m * nominal.ns
            || nominal.quantities.len() != nominal.ns
        {
            return Err(RobustError::Data("plant arrays of inconsistent sizes".into()));
        }
        let c = &v["controller"];
        let kind = if c["kind"] == "state_feedback" {
            Kind::StateFeedback
        } else {
            let k = &c["kind"];
            let re = r.floats(&k["poles_re"])?;
            let im = r.floats(&k["poles_im"])?;
            Kind::Dynamic {
                a: r.mat(&k["a"])?,
                b: r.mat(&k["b"])?,
                c: r.mat(&k["c"])?,
                poles: re.iter().zip(&im).map(|(&x, &y)| c64::new(x, y)).collect(),
            }
        };
        let controller = LoopController::from_kind(
            kind,
            r.u32s(&c["state_modes"])?,
            r.mat(&c["k"])?,
            c["filtered"].as_bool().unwrap_or(false),
        );
        let us = v["uncertainty"]
            .as_array()
            .ok_or_else(|| RobustError::Data("uncertainty".into()))?;
        if us.len() != 7 {
            return Err(RobustError::Data("uncertainty: expected 7 fields".into()));
        }
        let ps = us.iter().map(|x| r.param(x)).collect::<Result<Vec<_>, _>>()?;
        let uncertainty = Uncertainty {
            frequency: ps[0],
            damping: ps[1],
            actuator_shape: ps[2],
            sensor_shape: ps[3],
            actuator_gain: ps[4],
            sensor_gain: ps[5],
            delay_s: ps[6],
        };
        uncertainty.validate()?;
        let o = &v["options"];
        let sr = r.floats(&o["shift_range"])?;
        if sr.len() != 2 {
            return Err(RobustError::Data("shift_range".into()));
        }
        let options = RobustOptions {
            shift_range: (sr[0], sr[1]),
            disturbance: r.usize(&o["disturbance"])?,
            sensor: r.usize(&o["sensor"])?,
            peak_band: r.float(&o["peak_band"])?,
            reductions: o["reductions"].as_bool().unwrap_or(true),
            threads: r.usize(&o["threads"])?,
            worst_case_evaluations: r.usize(&o["worst_case_evaluations"])?,
        };
        let problem = Self::from_parts(nominal, controller, r.u32s(&v["controlled"])?, uncertainty, options)?;
        let s = &v["sampled"];
        if s.is_null() {
            return Ok(problem);
        }
        let sampled = SampledController {
            ts: r.float(&s["ts"])?,
            a: r.mat(&s["a"])?,
            b: r.mat(&s["b"])?,
            l: r.mat(&s["l"])?,
            k: r.mat(&s["k"])?,
        };
        let nx = sampled.a.nrows();
        if sampled.a.ncols() != nx || sampled.b.nrows() != nx || sampled.l.nrows() != nx || sampled.k.ncols() != nx {
            return Err(RobustError::Data("sampled controller of inconsistent sizes".into()));
        }
        problem.with_sampled(sampled)
    }
}

struct Reader;

impl Reader {
    fn float(&self, v: &Value) -> Result<f64, RobustError> {
        v.as_u64()
            .map(f64::from_bits)
            .ok_or_else(|| RobustError::Data("expected a float's bit pattern".into()))
    }
    fn floats(&self, v: &Value) -> Result<Vec<f64>, RobustError> {
        v.as_array()
            .ok_or_else(|| RobustError::Data("expected an array".into()))?
            .iter()
            .map(|x| self.float(x))
            .collect()
    }
    fn usize(&self, v: &Value) -> Result<usize, RobustError> {
        v.as_u64()
            .and_then(|x| usize::try_from(x).ok())
            .ok_or_else(|| RobustError::Data("expected a count".into()))
    }
    fn u32s(&self, v: &Value) -> Result<Vec<u32>, RobustError> {
        v.as_array()
            .ok_or_else(|| RobustError::Data("expected an array".into()))?
            .iter()
            .map(|x| {
                x.as_u64()
                    .and_then(|y| u32::try_from(y).ok())
                    .ok_or_else(|| RobustError::Data("expected a mode number".into()))
            })
            .collect()
    }
    fn mat(&self, v: &Value) -> Result<Mat<f64>, RobustError> {
        let (rows, cols) = (self.usize(&v["rows"])?, self.usize(&v["cols"])?);
        let d = self.floats(&v["data"])?;
        if rows.checked_mul(cols) != Some(d.len()) {
            return Err(RobustError::Data("matrix of inconsistent size".into()));
        }
        Ok(Mat::from_fn(rows, cols, |i, j| d[i * cols + j]))
    }
    fn param(&self, v: &Value) -> Result<Param, RobustError> {
        let bound = self.float(&v["bound"])?;
        let kind = v["distribution"].as_str().and_then(|d| d.parse().ok());
        let distribution = match kind {
            Some(DistributionKind::Uniform) => Distribution::Uniform,
            Some(DistributionKind::Normal) => Distribution::Normal {
                sigma: self.float(&v["sigma"])?,
            },
            None => return Err(RobustError::Data("distribution".into())),
        };
        Ok(Param { bound, distribution })
    }
}
