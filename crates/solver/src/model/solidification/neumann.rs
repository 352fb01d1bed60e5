//! Neumann's similarity solution for a melt freezing on a colder half-space.
//!
//! F. Neumann (lectures, c. 1860), as given by H. S. Carslaw and J. C. Jaeger, "Conduction of
//! Heat in Solids", 2nd ed., Oxford 1959, Sect. 11.2, extended to a substrate of another
//! material (the interface at a constant contact temperature T_c, as in Sect. 11.2's
//! composite problems). A melt at T_0 >= T_m fills z > 0 and touches a substrate (z < 0) at
//! T_sub at t = 0; a crust (the melt's solid) grows from the interface, its front at
//! s(t) = 2 lambda sqrt(alpha_c t). With the crust temperature
//! T_c + (T_m - T_c) erf(z / 2 sqrt(alpha_c t)) / erf(lambda), the melt's
//! T_0 - (T_0 - T_m) erfc(z / 2 sqrt(alpha_l t)) / erfc(lambda sqrt(alpha_c / alpha_l)) and
//! the substrate's T_sub + (T_c - T_sub) erfc(-z / 2 sqrt(alpha_sub t)):
//!
//!   interface:  e_c (T_m - T_c) / erf(lambda) = e_sub (T_c - T_sub),   e = sqrt(k rho c),
//!   front:      rho_c L lambda sqrt(pi alpha_c) = e_c (T_m - T_c) exp(-lambda^2) / erf(lambda)
//!                                                - e_l (T_0 - T_m) / erfcx(lambda sqrt(alpha_c / alpha_l)),
//!
//! (the Stefan condition rho L ds/dt = k_c dT_c/dz - k_l dT_l/dz at the front, times
//! sqrt(pi t); erfcx(y) = exp(y^2) erfc(y)).
//! A substrate held at its temperature (a Dirichlet wall) is e_sub = infinity, T_c = T_sub.
//! With L = 0 the front is the T_m isotherm of plain conduction.

use std::f64::consts::PI;

/// Thermal properties of one region \[SI\]: conductivity [W/(m K)], density [kg/m^3],
/// specific heat [J/(kg K)].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    pub conductivity: f64,
    pub density: f64,
    pub specific_heat: f64,
}

impl Region {
    /// Diffusivity k / (rho c) [m^2/s].
    pub fn diffusivity(&self) -> f64 {
        self.conductivity / (self.density * self.specific_heat)
    }

    /// Effusivity sqrt(k rho c) [W s^0.5 / (m^2 K)].
    pub fn effusivity(&self) -> f64 {
        (self.conductivity * self.density * self.specific_heat).sqrt()
    }
}

/// What the melt touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Substrate {
    /// Held at this temperature \[K\] (infinite effusivity).
    Held(f64),
    /// A half-space of these properties, initially at this temperature \[K\].
    HalfSpace(Region, f64),
}

/// One Neumann problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// The crust (the melt's material, solid).
    pub crust: Region,
    /// The melt.
    pub melt: Region,
    /// Latent heat released at the front [J/kg] (>= 0).
    pub latent_heat: f64,
    /// Front temperature \[K\].
    pub front_temperature: f64,
    /// Melt temperature far from the front \[K\] (>= the front temperature).
    pub melt_temperature: f64,
    /// What it freezes on.
    pub substrate: Substrate,
}

/// The solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// Dimensionless front constant lambda: s = 2 lambda sqrt(alpha_c t).
    pub lambda: f64,
    /// Contact temperature \[K\].
    pub contact_temperature: f64,
    /// Front constant K = 2 lambda sqrt(alpha_c) [m / s^0.5]: s = K sqrt(t).
    pub rate: f64,
}

impl Problem {
    /// The contact temperature for a given lambda (interface balance).
    fn contact(&self, lambda: f64) -> f64 {
        let tm = self.front_temperature;
        match self.substrate {
            Substrate::Held(t) => t,
            Substrate::HalfSpace(r, t) => {
                let a = self.crust.effusivity() / erf(lambda);
                let b = r.effusivity();
                (a * tm + b * t) / (a + b)
            }
        }
    }

    /// Front balance divided by sqrt(pi) / sqrt(t): heat conducted into the crust minus heat
    /// brought by the melt minus latent heat released, per unit area and sqrt(time) [W s^0.5
    /// / m^2]. Decreasing in lambda; the root is the solution.
    fn residual(&self, lambda: f64) -> f64 {
        let (c, l) = (self.crust, self.melt);
        let (tm, t0) = (self.front_temperature, self.melt_temperature);
        let tc = self.contact(lambda);
        // k_c dT/dz at the front: k_c (T_m - T_c) exp(-lambda^2) / (erf(lambda) sqrt(pi
        // alpha_c t)); times sqrt(pi t): e_c (T_m - T_c) exp(-lambda^2) / erf(lambda).
        let into_crust = if lambda > 0.0 {
            c.effusivity() * (tm - tc) * (-lambda * lambda).exp() / erf(lambda)
        } else {
            // lambda -> 0: (T_m - T_c) / erf(lambda) stays finite through the interface balance.
            match self.substrate {
                Substrate::Held(_) => f64::INFINITY,
                Substrate::HalfSpace(r, t) => r.effusivity() * (tm - t),
            }
        };
        // The melt's flux into the front: k_l (T_0 - T_m) exp(-y^2) / (erfc(y) sqrt(pi alpha_l
        // t)), y = lambda sqrt(alpha_c / alpha_l); times sqrt(pi t): e_l (T_0 - T_m) / erfcx(y).
        let y = lambda * (c.diffusivity() / l.diffusivity()).sqrt();
        let from_melt = l.effusivity() * (t0 - tm) / erfcx(y);
        // rho_c L ds/dt = rho_c L lambda sqrt(alpha_c / t); times sqrt(pi t).
        let latent = c.density * self.latent_heat * lambda * (c.diffusivity() * PI).sqrt();
        into_crust - from_melt - latent
    }

    /// Solves for lambda by bisection. None when the melt does not freeze (its superheat
    /// outweighs the substrate's pull, or the substrate is not colder than the front).
    pub fn solve(&self) -> Option<Solution> {
        let tm = self.front_temperature;
        let cold = match self.substrate {
            Substrate::Held(t) | Substrate::HalfSpace(_, t) => t,
        };
        if cold >= tm || cold.is_nan() || self.residual(0.0) <= 0.0 {
            return None;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        while self.residual(hi) > 0.0 {
            hi *= 2.0;
            if hi > 1e3 {
                return None;
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.residual(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let lambda = 0.5 * (lo + hi);
        Some(Solution {
            lambda,
            contact_temperature: self.contact(lambda),
            rate: 2.0 * lambda * self.crust.diffusivity().sqrt(),
        })
    }
}

/// The error function (Taylor series below 2, continued fraction of erfc from 2; error
/// below 1e-15).
pub fn erf(x: f64) -> f64 {
    if x < 0.0 {
        return -erf(-x);
    }
    if x < 2.0 {
        // erf x = 2/sqrt(pi) sum_n (-1)^n x^(2n+1) / (n! (2n+1)).
        let (mut term, mut sum, x2) = (x, x, x * x);
        for n in 1..200 {
            term *= -x2 / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        2.0 / PI.sqrt() * sum
    } else {
        1.0 - erfcx(x) * (-x * x).exp()
    }
}

/// The scaled complementary error function exp(x^2) erfc(x) for x >= 0.
pub fn erfcx(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    if x < 2.0 {
        (x * x).exp() * (1.0 - erf(x))
    } else {
        // erfc x = exp(-x^2)/sqrt(pi) * 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + 2/(x + ...))))),
        // evaluated from the tail.
        let mut f = x;
        for k in (1..60).rev() {
            f = x + 0.5 * k as f64 / f;
        }
        1.0 / (PI.sqrt() * f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_tabulated_values() {
        // Abramowitz & Stegun, Table 7.1, and erfc(3) = 2.209049699858544e-5.
        for (x, e) in [
            (0.5, 0.520_499_877_813_046_5),
            (1.0, 0.842_700_792_949_714_9),
            (2.0, 0.995_322_265_018_952_7),
            (2.9, 0.999_958_902_121_900_5),
        ] {
            assert!((erf(x) - e).abs() < 1e-14, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + e).abs() < 1e-14);
        }
        let erfc3 = erfcx(3.0) * (-9.0f64).exp();
        assert!(
            (erfc3 / 2.209_049_699_858_544e-5 - 1.0).abs() < 1e-12,
            "{erfc3}"
        );
        // Continuity of erfcx across its two branches.
        let (a, b) = (erfcx(2.0 - 1e-9), erfcx(2.0 + 1e-9));
        assert!((a - b).abs() < 1e-9 * a);
    }

    /// One region, melt at the front temperature, held wall: lambda exp(lambda^2) erf(lambda)
    /// = Ste / sqrt(pi), whose roots for Ste = 0.1, 1 and 2 are 0.2200, 0.6201 and 0.8006
    /// (e.g. Alexiades & Solomon, "Mathematical Modeling of Melting and Freezing Processes",
    /// Table 2.1).
    #[test]
    fn one_phase_roots_are_the_tabulated_ones() {
        let r = Region {
            conductivity: 2.0,
            density: 3000.0,
            specific_heat: 1000.0,
        };
        for (ste, lambda) in [(0.1, 0.2200), (1.0, 0.6201), (2.0, 0.8006)] {
            let dt = 500.0;
            let p = Problem {
                crust: r,
                melt: r,
                latent_heat: r.specific_heat * dt / ste,
                front_temperature: 2000.0,
                melt_temperature: 2000.0,
                substrate: Substrate::Held(2000.0 - dt),
            };
            let s = p.solve().unwrap();
            assert!((s.lambda - lambda).abs() < 1e-4, "Ste {ste}: {}", s.lambda);
            assert_eq!(s.contact_temperature, 1500.0);
            assert!((s.rate - 2.0 * s.lambda * r.diffusivity().sqrt()).abs() < 1e-18);
        }
    }

    /// Without latent heat the front is the T_m isotherm of conduction between two
    /// half-spaces of one material: erf(lambda) = (T_m - T_c) / (T_0 - T_c) and
    /// T_c = (T_0 + T_sub) / 2.
    #[test]
    fn no_latent_heat_is_plain_conduction() {
        let r = Region {
            conductivity: 5.0,
            density: 3950.0,
            specific_heat: 1888.0,
        };
        let p = Problem {
            crust: r,
            melt: r,
            latent_heat: 0.0,
            front_temperature: 2300.0,
            melt_temperature: 2500.0,
            substrate: Substrate::HalfSpace(r, 300.0),
        };
        let s = p.solve().unwrap();
        assert!((s.contact_temperature - 1400.0).abs() < 1e-9);
        assert!(
            (erf(s.lambda) - 900.0 / 1100.0).abs() < 1e-12,
            "{}",
            s.lambda
        );
    }

    /// Superheat slows the front; a substrate warmer than the front, or a melt too hot,
    /// freezes nothing; a finite substrate raises the contact temperature above a held
    /// wall's.
    #[test]
    fn superheat_and_substrate_slow_the_front() {
        let crust = Region {
            conductivity: 6.0,
            density: 3950.0,
            specific_heat: 1300.0,
        };
        let melt = Region {
            conductivity: 5.0,
            density: 3950.0,
            specific_heat: 1888.0,
        };
        let steel = Region {
            conductivity: 22.0,
            density: 7850.0,
            specific_heat: 480.0,
        };
        let base = Problem {
            crust,
            melt,
            latent_heat: 1.09e6,
            front_temperature: 2325.0,
            melt_temperature: 2325.0,
            substrate: Substrate::Held(300.0),
        };
        let held = base.solve().unwrap().lambda;
        let hot = Problem {
            melt_temperature: 2500.0,
            ..base
        };
        assert!(hot.solve().unwrap().lambda < held);
        let on_steel = Problem {
            substrate: Substrate::HalfSpace(steel, 300.0),
            ..hot
        };
        let s = on_steel.solve().unwrap();
        assert!(s.lambda < hot.solve().unwrap().lambda);
        assert!(s.contact_temperature > 300.0 && s.contact_temperature < 2325.0);
        // The interface balance holds at the solution.
        let lhs = crust.effusivity() * (2325.0 - s.contact_temperature) / erf(s.lambda);
        let rhs = steel.effusivity() * (s.contact_temperature - 300.0);
        assert!((lhs / rhs - 1.0).abs() < 1e-9);
        let warm = Problem {
            substrate: Substrate::Held(2400.0),
            ..base
        };
        assert!(warm.solve().is_none());
        let scorching = Problem {
            melt_temperature: 1e6,
            ..on_steel
        };
        assert!(scorching.solve().is_none());
    }
}
