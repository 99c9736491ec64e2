use rotchain::dynamics::{eigenvalues, Air, LumpedModel};
use rotchain::lumped::{Masses, PAPER_STIFFNESS};
use rotchain::spectrum::{lambda_max, Search};
use rotchain::Chain;
fn main() {
    for links in [10usize, 20] {
        for q in [(13.706655167199006, 11.594427425194713, 0.9099096550368879)] {
            let m = LumpedModel::new(Chain::default(), links, PAPER_STIFFNESS, Some(Air::default())).unwrap().with_masses(Masses::Rods);
            let p = m.chain.point(q.0, q.1, q.2).unwrap();
            let jac = m.blocks_from(&m.equilibrium(&p).unwrap(), &p).unwrap();
            let mut ev = eigenvalues(&jac.dense()).unwrap();
            ev.retain(|z| z.1 >= 0.0);
            ev.sort_by(|a, b| a.1.total_cmp(&b.1));
            println!("N={links} {q:?}");
            for z in ev.iter() { println!("  {:.6e} {:.6e}", z.0, z.1); }
            println!("{:?}", lambda_max(&jac, &Search::default()).unwrap());
        }
    }
}
