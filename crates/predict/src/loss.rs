//! The training loss: Gaussian NLL of the future velocities + β·KL(q‖p) + γ/2·Σθ².

use crate::model::LbmOutput;
use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::Tensor;

/// ½ ln 2π.
pub const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// The negative log-likelihood of `target` under independent Gaussians `N(mean, exp(log_sigma)²)`,
/// per 2-D future velocity: Σ over (x, y) of ½((y − μ)/σ)² + ln σ + ½ ln 2π, averaged over every
/// other axis. All `[B, T, T_H, 2]` → `[1]`.
pub fn gaussian_nll(mean: Tensor<4>, log_sigma: Tensor<4>, target: Tensor<4>) -> Tensor<1> {
    let [b, t, h, _] = mean.dims();
    let z = (target - mean) * log_sigma.clone().neg().exp();
    let per = z.square() * 0.5 + log_sigma + HALF_LN_2PI;
    per.sum() / (b * t * h) as f64
}

/// The squared Euclidean norm of every float parameter of a module, halved: `[1]`.
pub fn l2_half<M: Module>(module: &M) -> Option<Tensor<1>> {
    #[derive(Default)]
    struct Sum(Option<Tensor<1>>);
    impl ModuleVisitor for Sum {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let s = param.val().square().sum();
            self.0 = Some(match self.0.take() {
                Some(a) => a + s,
                None => s,
            });
        }
    }
    let mut s = Sum::default();
    module.visit(&mut s);
    s.0.map(|t| t * 0.5)
}

/// The loss parts of one batch.
#[derive(Debug)]
pub struct Loss {
    pub total: Tensor<1>,
    pub nll: Tensor<1>,
    pub kl: Tensor<1>,
}

/// NLL (all observed steps, or only the last) + β·KL (mean over batch and steps) + γ·L2/2.
pub fn loss<M: Module>(
    out: LbmOutput,
    target: Tensor<4>,
    beta: f64,
    gamma: f64,
    model: &M,
    last_step_only: bool,
) -> Loss {
    let (mean, log_sigma, target, kl) = if last_step_only {
        let [_, t, _, _] = out.mean.dims();
        (
            out.mean.narrow(1, t - 1, 1),
            out.log_sigma.narrow(1, t - 1, 1),
            target.narrow(1, t - 1, 1),
            out.kl.narrow(1, t - 1, 1),
        )
    } else {
        (out.mean, out.log_sigma, target, out.kl)
    };
    let nll = gaussian_nll(mean, log_sigma, target);
    let kl = kl.mean();
    let mut total = nll.clone() + kl.clone() * beta;
    if gamma > 0.0
        && let Some(l2) = l2_half(model)
    {
        total = total + l2 * gamma;
    }
    Loss { total, nll, kl }
}
