//! The quadratic navigation potential phi_v = k_v/2 ((x - x_d)^2 + (y - y_d)^2) and the
//! geometry it induces: the level sets (7) and the switching submanifolds M_sigma.

use nalgebra::Vector2;

use crate::real::Real;

/// A navigation potential phi_v (Sec. III) and the geometry the supervisor needs of it.
pub trait Potential<T: Real>: Copy {
    fn phi_v(&self, x: T, y: T) -> T;
    /// (d phi_v/dx, d phi_v/dy).
    fn gradient(&self, x: T, y: T) -> Vector2<T>;
    /// Distance from (x, y) to M_sigma = {grad phi_v . normal = 0}, normal = (cos, sin) theta_sigma.
    fn dist_along(&self, x: T, y: T, normal: (T, T)) -> T;
    /// > 0 in the free space (infinite where there are no obstacles).
    fn clearance(&self, x: T, y: T) -> T;
}

impl<T: Real> Potential<T> for Quadratic<T> {
    #[inline(always)]
    fn phi_v(&self, x: T, y: T) -> T {
        Quadratic::phi_v(self, x, y)
    }
    #[inline(always)]
    fn gradient(&self, x: T, y: T) -> Vector2<T> {
        Quadratic::gradient(self, x, y)
    }
    #[inline(always)]
    fn dist_along(&self, x: T, y: T, normal: (T, T)) -> T {
        Quadratic::dist_along(self, x, y, normal)
    }
    #[inline(always)]
    fn clearance(&self, _x: T, _y: T) -> T {
        T::splat(f64::INFINITY)
    }
}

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
