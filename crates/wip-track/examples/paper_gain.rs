//! The paper's gain: eigenvalues, the largest stable sampling period on its own
//! linear model, and on the variational model (`cargo run -p wip-track --example paper_gain`).
use wip_track::lqr::{
    design_paper_lqr, largest_stable_period, paper_gain_on_variational, sampled_stability,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = wip_model::Params::default();
    let d = design_paper_lqr(&p, 0.0)?;
    println!("A = {}\nB = {}\nK = {}", d.model.a, d.model.b, d.k);
    println!("eigenvalues: {:?}", d.eigenvalues);
    println!("residual {:.2e}", d.riccati_residual);
    let model = wip_model::Model::new(p)?;
    for h in [0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 1e-4] {
        println!(
            "h {h}: linear ZOH ρ {:.4}, variational ρ {:.4}",
            sampled_stability(&d.model, &d.k, h).spectral_radius,
            paper_gain_on_variational(&model, &d.k, h)?
        );
    }
    println!(
        "largest stable period on (21): {:?}",
        largest_stable_period(&d.model, &d.k, 1e-6, 0.05)
    );
    Ok(())
}
