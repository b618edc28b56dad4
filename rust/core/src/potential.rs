//! The quadratic navigation potential phi_v = k_v/2 ((x - x_d)^2 + (y - y_d)^2) and the
//! geometry it induces: the level sets (7) and the switching submanifolds M_sigma.

use nalgebra::Vector2;

use crate::real::Real;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic<T = f64> {
    pub k_v: T,
    pub x_d: T,
    pub y_d: T,
}

impl<T: Real> Quadratic<T> {
    #[inline(always)]
    pub fn phi_v(&self, x: T, y: T) -> T {
        let (ex, ey) = (x - self.x_d, y - self.y_d);
        self.k_v * (ex * ex + ey * ey) * 0.5
    }

    /// (d phi_v/dx, d phi_v/dy).
    #[inline(always)]
    pub fn gradient(&self, x: T, y: T) -> Vector2<T> {
        Vector2::new(self.k_v * (x - self.x_d), self.k_v * (y - self.y_d))
    }

    /// Distance from (x, y) to M_sigma = {grad phi_v . (cos theta_sigma, sin theta_sigma) = 0},
    /// the line through (x_d, y_d) with unit normal `normal` = (cos theta_sigma, sin theta_sigma).
    #[inline(always)]
    pub fn dist_along(&self, x: T, y: T, normal: (T, T)) -> T {
        ((x - self.x_d) * normal.0 + (y - self.y_d) * normal.1).abs()
    }

    /// Distance from (x, y) to M_sigma for the heading angle theta_sigma.
    pub fn dist_to_submanifold(&self, x: T, y: T, theta_sigma: T) -> T {
        let (sin, cos) = theta_sigma.sin_cos();
        self.dist_along(x, y, (cos, sin))
    }
}

impl Quadratic<f64> {
    /// Radius of the level set L_l (7): the disc phi_v <= l has radius sqrt(2 l / k_v).
    pub fn level_radius(&self, l: f64) -> f64 {
        (2.0 * l / self.k_v).sqrt()
    }
}
