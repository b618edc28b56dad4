//! The quadratic navigation potential phi_v = k_v/2 ((x - x_d)^2 + (y - y_d)^2) and the
//! geometry it induces: the level sets (7) and the switching submanifolds M_sigma.

use nalgebra::Vector2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    pub k_v: f64,
    pub x_d: f64,
    pub y_d: f64,
}

impl Quadratic {
    pub fn phi_v(&self, x: f64, y: f64) -> f64 {
        let (ex, ey) = (x - self.x_d, y - self.y_d);
        0.5 * self.k_v * (ex * ex + ey * ey)
    }

    /// (d phi_v/dx, d phi_v/dy).
    pub fn gradient(&self, x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(self.k_v * (x - self.x_d), self.k_v * (y - self.y_d))
    }

    /// Distance from (x, y) to M_sigma = {grad phi_v . (cos theta_sigma, sin theta_sigma) = 0},
    /// the line through (x_d, y_d) with normal (cos theta_sigma, sin theta_sigma).
    pub fn dist_to_submanifold(&self, x: f64, y: f64, theta_sigma: f64) -> f64 {
        let (sin, cos) = theta_sigma.sin_cos();
        ((x - self.x_d) * cos + (y - self.y_d) * sin).abs()
    }

    /// Radius of the level set L_l (7): the disc phi_v <= l has radius sqrt(2 l / k_v).
    pub fn level_radius(&self, l: f64) -> f64 {
        (2.0 * l / self.k_v).sqrt()
    }
}
