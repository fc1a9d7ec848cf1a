use modal_core::structures::*;
fn main() {
    for n in [50usize, 100, 200, 400] {
        let fe = FeBeam { n_elements: n, ..FeBeam::thesis() };
        let t = std::time::Instant::now();
        let r = fe.solve(6, 0.0).unwrap();
        let f = r.model.frequencies_hz();
        println!("{n} {:.9} {:.9} norm err {:e} {:?}", f[0], f[5], r.mass_normalisation_error(), t.elapsed());
    }
}
