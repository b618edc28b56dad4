//! A navigation potential with circular obstacles: the sphere world of Rimon and Koditschek
//! (ref. [14]), phi_RK = gamma / (gamma^kappa + beta)^(1/kappa) with gamma = |q - q_d|^2 and
//! beta the product of the obstacle functions, scaled so that near the goal it equals the
//! quadratic k_v/2 |q - q_d|^2. The switching submanifolds are then curves, and the bound (15)
//! does not apply.

use nalgebra::Vector2;

use crate::error::Error;
use crate::potential::Potential;
use crate::real::Real;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    pub x: f64,
    pub y: f64,
    pub r: f64,
}

/// The free space: a disc of `radius` about `center` minus the obstacle discs.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub center: (f64, f64),
    pub radius: f64,
    pub obstacles: Vec<Obstacle>,
    /// The exponent kappa of the navigation function (large enough: no spurious minima).
    pub kappa: f64,
}

impl World {
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name: &'static str, value: f64, reason: &str| Error::InvalidSetting {
            name,
            value: value.to_string(),
            reason: reason.to_string(),
        };
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(bad("world.radius", self.radius, "must be finite and > 0"));
        }
        if !(self.kappa.is_finite() && self.kappa >= 1.0) {
            return Err(bad("world.kappa", self.kappa, "must be finite and >= 1"));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let (dx, dy) = (o.x - self.center.0, o.y - self.center.1);
            if !(o.r.is_finite() && o.r > 0.0 && o.x.is_finite() && o.y.is_finite()) {
                return Err(bad(
                    "world.obstacles",
                    i as f64,
                    "obstacle i needs a finite centre and radius > 0",
                ));
            }
            if dx.hypot(dy) + o.r >= self.radius {
                return Err(bad(
                    "world.obstacles",
                    i as f64,
                    "obstacle i must lie inside the world",
                ));
            }
            for (j, p) in self.obstacles.iter().enumerate().take(i) {
                if (o.x - p.x).hypot(o.y - p.y) <= o.r + p.r {
                    return Err(bad(
                        "world.obstacles",
                        i as f64,
                        &format!("obstacles {j} and i overlap"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// beta(q) = (R^2 - |q - c|^2) prod_i (|q - o_i|^2 - r_i^2) and its gradient.
    #[inline(always)]
    pub fn beta<T: Real>(&self, x: T, y: T) -> (T, Vector2<T>) {
        let (cx, cy) = (x - T::splat(self.center.0), y - T::splat(self.center.1));
        let mut beta = T::splat(self.radius * self.radius) - (cx * cx + cy * cy);
        let mut grad = Vector2::new(-(cx * 2.0), -(cy * 2.0));
        for o in &self.obstacles {
            let (ox, oy) = (x - T::splat(o.x), y - T::splat(o.y));
            let b = ox * ox + oy * oy - T::splat(o.r * o.r);
            grad = grad * b + Vector2::new(ox * 2.0, oy * 2.0) * beta;
            beta *= b;
        }
        (beta, grad)
    }
}

/// beta is floored here where the potential is evaluated: outside the free space (an RK4 stage
/// may step past a wall) the potential stays finite, so the step ends and the robot is reported
/// "collided" by its clearance, not "diverged" by a NaN.
pub const BETA_FLOOR: f64 = 1e-300;

/// The sphere-world potential for a pack of robots (each with its goal and k_v).
#[derive(Debug, Clone, Copy)]
pub struct SphereWorld<'a, T> {
    pub world: &'a World,
    pub k_v: T,
    pub x_d: T,
    pub y_d: T,
    /// k_v/2 beta(q_d)^(1/kappa): phi_v = k_v/2 |q - q_d|^2 + o(|q - q_d|^2) at the goal.
    pub scale: T,
}

impl<'a, T: Real> SphereWorld<'a, T> {
    pub fn new(world: &'a World, k_v: T, x_d: T, y_d: T) -> Self {
        let (beta_goal, _) = world.beta(x_d, y_d);
        let scale = k_v * 0.5 * beta_goal.powf(1.0 / world.kappa);
        Self {
            world,
            k_v,
            x_d,
            y_d,
            scale,
        }
    }
}

impl<T: Real> Potential<T> for SphereWorld<'_, T> {
    #[inline(always)]
    fn phi_v(&self, x: T, y: T) -> T {
        let (ex, ey) = (x - self.x_d, y - self.y_d);
        let gamma = ex * ex + ey * ey;
        let beta = self.world.beta(x, y).0.max(T::splat(BETA_FLOOR));
        let kappa = self.world.kappa;
        self.scale * gamma / (gamma.powf(kappa) + beta).powf(1.0 / kappa)
    }

    /// grad phi_RK = (gamma^kappa + beta)^(-1 - 1/kappa) (beta grad gamma - gamma/kappa grad beta).
    #[inline(always)]
    fn gradient(&self, x: T, y: T) -> Vector2<T> {
        let (ex, ey) = (x - self.x_d, y - self.y_d);
        let gamma = ex * ex + ey * ey;
        let (beta, grad_beta) = self.world.beta(x, y);
        let beta = beta.max(T::splat(BETA_FLOOR));
        let kappa = self.world.kappa;
        let factor = self.scale * (gamma.powf(kappa) + beta).powf(-1.0 - 1.0 / kappa);
        let pull = gamma * (1.0 / kappa);
        Vector2::new(
            factor * (beta * ex * 2.0 - pull * grad_beta[0]),
            factor * (beta * ey * 2.0 - pull * grad_beta[1]),
        )
    }

    /// dist to M_sigma = {g = grad phi_v . n = 0} to first order: |g| / |grad g|, with grad g
    /// by central differences (exact for the quadratic potential, whose M_sigma is a line).
    #[inline(always)]
    fn dist_along(&self, x: T, y: T, normal: (T, T)) -> T {
        let g = |x: T, y: T| {
            let grad = self.gradient(x, y);
            grad[0] * normal.0 + grad[1] * normal.1
        };
        let h = T::splat(1e-6) * (T::splat(1.0) + x.abs() + y.abs());
        let two_h = h * 2.0;
        let gx = (g(x + h, y) - g(x - h, y)) / two_h;
        let gy = (g(x, y + h) - g(x, y - h)) / two_h;
        g(x, y).abs() / (gx * gx + gy * gy).sqrt()
    }

    #[inline(always)]
    fn clearance(&self, x: T, y: T) -> T {
        self.world.beta(x, y).0
    }
}
