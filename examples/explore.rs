use rotchain::dynamics::{Air, Eigensolver, LumpedModel};
use rotchain::lumped::{Masses, PAPER_STIFFNESS};
use rotchain::Chain;
fn main() {
    let chain = Chain::default();
    let masses = if std::env::args().nth(1).as_deref() == Some("rods") { Masses::Rods } else { Masses::Points };
    let n: usize = std::env::args().nth(2).map_or(20, |s| s.parse().unwrap());
    let mut s = 12345u64;
    let mut u = move || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s >> 11) as f64 / (1u64 << 53) as f64 };
    let pts: Vec<_> = (0..100).map(|_| [1.0 + 39.0 * u(), 0.42 + 20.58 * u(), 0.01 + 0.989 * u()]).collect();
    let m = LumpedModel::new(chain, n, PAPER_STIFFNESS * n as f64 / 10.0, Some(Air::default())).unwrap().with_masses(masses).solved_by(Eigensolver::Structured);
    let mut acc = 0.0;
    for q in &pts { let p = chain.point(q[0], q[1], q[2]).unwrap(); acc += m.lambda_max_at(&p).unwrap(); }
    println!("{acc}");
}
