//! The Earth as a figure, a gravity field and a rotation: WGS-84 (or a sphere), geodetic <->
//! Earth-centred coordinates, radii of curvature, point-mass + J2 gravitation, local NED axes,
//! and the two ways a trajectory is tied to a place (docs/environment.md):
//!
//! - [`Site`]: where the release is (geodetic latitude, longitude, height), its local NED axes
//!   and the local tangent plane whose north/east coordinates are `downrange_m`/`crossrange_m`.
//!   With the flat Earth, latitude and longitude come from that plane ([`Site::flat_lat_lon`]).
//! - [`RotatingEarth`]: the rotating ellipsoid as seen from the launch-centred inertial frame I
//!   in which the equations of motion are integrated (the NED axes of the release point at
//!   t = 0, fixed in inertial space, origin at the tangent plane's origin). I differs from an
//!   Earth-centred inertial frame by a constant translation and rotation only, so integrating
//!   in it is exactly integrating in ECI.
//!
//! Frames: ECEF E (z along the rotation axis toward north, x through latitude 0, longitude 0);
//! ECI coincides with ECEF at t = 0 and ECEF turns about z at omega, so a vector's ECEF
//! components are r_E = R3(omega t) r_ECI (R3 the passive rotation about z). Local NED at a
//! geodetic point: x north, y east, z down along the ellipsoid normal.

use nalgebra::{Matrix3, Vector3};

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 inverse flattening.
pub const WGS84_INV_F: f64 = 298.257_223_563;
/// WGS-84 gravitational parameter (with the atmosphere), m^3/s^2.
pub const WGS84_GM_M3_S2: f64 = 3.986_004_418e14;
/// WGS-84 Earth rotation rate, rad/s.
pub const WGS84_OMEGA_RPS: f64 = 7.292_115e-5;
/// Second zonal harmonic: J2 = -sqrt(5) C20 with WGS-84's normalised C20 = -0.484166774985e-3
/// (NIMA TR8350.2). With it the local gravity at 30 000 ft over the equator is the NESC check
/// cases' (NASA/TM-2015-218675; tools 03 to 06 agree to 1e-10 ft/s^2, chutesim to 1e-8), where EGM96's
/// C20 = -0.484165371736e-3 (J2 = 1.08262668e-3) would be 1.5e-7 ft/s^2 weaker.
pub const WGS84_J2: f64 = 1.082_629_989_05e-3;

/// An oblate (or spherical) rotating Earth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Earth {
    /// Semi-major (equatorial) axis, m.
    pub a_m: f64,
    /// Semi-minor (polar) axis, m.
    pub b_m: f64,
    /// First eccentricity squared, (a^2 - b^2) / a^2.
    pub e2: f64,
    pub gm_m3_s2: f64,
    pub j2: f64,
    /// Rotation rate about the polar axis (north), rad/s.
    pub omega_rps: f64,
}

impl Earth {
    /// WGS-84 with J2 gravity.
    pub fn wgs84() -> Earth {
        Earth::new(
            WGS84_A_M,
            1.0 / WGS84_INV_F,
            WGS84_GM_M3_S2,
            WGS84_J2,
            WGS84_OMEGA_RPS,
        )
    }

    /// A sphere of `radius_m` with point-mass gravity `gm_m3_s2`, turning at `omega_rps`.
    pub fn sphere(radius_m: f64, gm_m3_s2: f64, omega_rps: f64) -> Earth {
        Earth::new(radius_m, 0.0, gm_m3_s2, 0.0, omega_rps)
    }

    pub fn new(a_m: f64, flattening: f64, gm_m3_s2: f64, j2: f64, omega_rps: f64) -> Earth {
        let b_m = a_m * (1.0 - flattening);
        Earth {
            a_m,
            b_m,
            e2: flattening * (2.0 - flattening),
            gm_m3_s2,
            j2,
            omega_rps,
        }
    }

    /// Meridian (M) and prime-vertical (N) radii of curvature at geodetic latitude `lat`, m.
    pub fn radii_m(&self, lat: f64) -> (f64, f64) {
        let s = lat.sin();
        let w2 = 1.0 - self.e2 * s * s;
        let w = w2.sqrt();
        let n = self.a_m / w;
        let m = self.a_m * (1.0 - self.e2) / (w2 * w);
        (m, n)
    }

    /// Earth-centred (ECEF) position of geodetic latitude, longitude (rad) and height, m.
    pub fn geodetic_to_ecef(&self, lat: f64, lon: f64, h_m: f64) -> Vector3<f64> {
        let (_, n) = self.radii_m(lat);
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        Vector3::new(
            (n + h_m) * cl * co,
            (n + h_m) * cl * so,
            (n * (1.0 - self.e2) + h_m) * sl,
        )
    }

    /// Geodetic latitude (as its cosine and sine) and height above the ellipsoid of a point at
    /// distance `p` >= 0 from the polar axis and `z` along it (north positive). Heikkinen's
    /// closed form (1982) for the ellipsoid, exact to rounding (sub-micrometre near the
    /// Earth); the direct formula for a sphere.
    #[inline]
    pub fn meridian_geodetic(&self, p: f64, z: f64) -> (f64, f64, f64) {
        let (a, b, e2) = (self.a_m, self.b_m, self.e2);
        if e2 == 0.0 {
            let r = p.hypot(z);
            return if r > 0.0 {
                (p / r, z / r, r - a)
            } else {
                (1.0, 0.0, -a)
            };
        }
        let (p2, z2) = (p * p, z * z);
        let e4 = e2 * e2;
        let ff = 54.0 * b * b * z2;
        let g = p2 + (1.0 - e2) * z2 - e2 * (a * a - b * b);
        let c = e4 * ff * p2 / (g * g * g);
        let s = (1.0 + c + (c * c + 2.0 * c).sqrt()).cbrt();
        let k = s + 1.0 + 1.0 / s;
        let pp = ff / (3.0 * k * k * g * g);
        let q = (1.0 + 2.0 * e4 * pp).sqrt();
        let r0 = -pp * e2 * p / (1.0 + q)
            + (0.5 * a * a * (1.0 + 1.0 / q)
                - pp * (1.0 - e2) * z2 / (q * (1.0 + q))
                - 0.5 * pp * p2)
                .max(0.0)
                .sqrt();
        let t = p - e2 * r0;
        let u = (t * t + z2).sqrt();
        let v = (t * t + (1.0 - e2) * z2).sqrt();
        let z0 = b * b * z / (a * v);
        let h = u * (1.0 - b * b / (a * v));
        // tan(lat) = (z + e'^2 z0) / p with e'^2 = e2 / (1 - e2).
        let num = z + e2 / (1.0 - e2) * z0;
        let r = num.hypot(p);
        if r > 0.0 {
            (p / r, num / r, h)
        } else {
            (1.0, 0.0, h)
        }
    }

    /// Geodetic latitude, longitude (rad, longitude in (-pi, pi]) and height (m) of an ECEF
    /// position.
    pub fn ecef_to_geodetic(&self, r: &Vector3<f64>) -> (f64, f64, f64) {
        let p = r.x.hypot(r.y);
        let (c, s, h) = self.meridian_geodetic(p, r.z);
        (s.atan2(c), r.y.atan2(r.x), h)
    }

    /// Gravitational acceleration (point mass and J2; no centrifugal term) at `r` from the
    /// Earth's centre, in any axes in which `k` is the unit polar axis (north), m/s^2.
    #[inline]
    pub fn gravitation(&self, r: &Vector3<f64>, k: &Vector3<f64>) -> Vector3<f64> {
        let r2 = r.norm_squared();
        let inv_r2 = 1.0 / r2;
        let inv_r3 = inv_r2 * inv_r2.sqrt();
        let z = r.dot(k);
        let point = -self.gm_m3_s2 * inv_r3;
        if self.j2 == 0.0 {
            return r * point;
        }
        // -(3/2) J2 mu a^2 / r^5 [(1 - 5 z^2/r^2) r + 2 z k]
        let j = -1.5 * self.j2 * self.gm_m3_s2 * self.a_m * self.a_m * inv_r3 * inv_r2;
        let zz = 5.0 * z * z * inv_r2;
        r * (point + j * (1.0 - zz)) + k * (2.0 * j * z)
    }

    /// Gravitational potential (of [`Earth::gravitation`], g = -grad V), J/kg: negative,
    /// -mu/r (1 - J2 (a/r)^2 (3 z^2/r^2 - 1)/2).
    pub fn potential_j_per_kg(&self, r: &Vector3<f64>, k: &Vector3<f64>) -> f64 {
        let rn = r.norm();
        let sin_psi = r.dot(k) / rn;
        let ar = self.a_m / rn;
        -self.gm_m3_s2 / rn * (1.0 - self.j2 * ar * ar * 0.5 * (3.0 * sin_psi * sin_psi - 1.0))
    }
}

/// C_EN: local NED axes at geodetic (lat, lon) to ECEF (its columns are north, east, down).
pub fn dcm_ecef_ned(lat: f64, lon: f64) -> Matrix3<f64> {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    Matrix3::new(
        -sl * co,
        -so,
        -cl * co,
        -sl * so,
        co,
        -cl * so,
        cl,
        0.0,
        -sl,
    )
}

/// Longitude wrapped into (-pi, pi].
fn wrap_lon(lon: f64) -> f64 {
    crate::model::wrap_pi(lon)
}

/// The release point and its local tangent plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// The figure that latitude and longitude refer to (WGS-84 with the flat Earth).
    pub earth: Earth,
    /// Geodetic latitude and longitude of the release point, rad.
    pub lat0: f64,
    pub lon0: f64,
    /// Height of the terrain above the ellipsoid (`environment.ground_alt_msl_m`), m.
    pub ground_m: f64,
    /// The release point's tangent-plane coordinates (`release.downrange_m`,
    /// `release.crossrange_m`), m.
    pub north0_m: f64,
    pub east0_m: f64,
    /// NED at the release point to ECEF.
    pub c_en0: Matrix3<f64>,
    /// ECEF position of the tangent plane's origin: the point (0, 0, 0) of (north, east, down)
    /// coordinates, on the terrain, the release point at (north0, east0, -alt).
    pub origin_ecef: Vector3<f64>,
}

impl Site {
    /// The site of a release at geodetic (lat0, lon0) (rad), `alt_m` above terrain of height
    /// `ground_m`, at tangent-plane coordinates (north0, east0).
    pub fn new(
        earth: Earth,
        lat0: f64,
        lon0: f64,
        ground_m: f64,
        alt_m: f64,
        north0_m: f64,
        east0_m: f64,
    ) -> Site {
        let c_en0 = dcm_ecef_ned(lat0, lon0);
        let release = earth.geodetic_to_ecef(lat0, lon0, ground_m + alt_m);
        let origin_ecef = release - c_en0 * Vector3::new(north0_m, east0_m, -alt_m);
        Site {
            earth,
            lat0,
            lon0,
            ground_m,
            north0_m,
            east0_m,
            c_en0,
            origin_ecef,
        }
    }

    /// Geodetic latitude and longitude (rad) of the flat Earth's point with tangent-plane
    /// coordinates (north, east): the release point's plus the north and east distances over
    /// the meridian and prime-vertical radii of curvature at the release latitude, at the
    /// terrain's height (the flat Earth's verticals are parallel, so a point has the latitude
    /// and longitude of the ground point below it). Exact to first order: a distance north
    /// is the same distance along the meridian. At a pole (where east is undefined) the
    /// plane is mapped by its polar coordinates about the pole instead.
    pub fn flat_lat_lon(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let (m, n) = self.earth.radii_m(self.lat0);
        let (dn, de) = (north_m - self.north0_m, east_m - self.east0_m);
        let (rm, rn) = (m + self.ground_m, n + self.ground_m);
        let cos_lat0 = self.lat0.cos();
        if cos_lat0 < 1e-12 {
            // NED at a pole follows `dcm_ecef_ned`: north points along the meridian lon0 + 180
            // deg at the north pole (lon0 at the south pole).
            let pole = self.lat0.signum();
            let colat = dn.hypot(de) / rm;
            // Horizontal ECEF direction of the displacement.
            let (so, co) = self.lon0.sin_cos();
            let x = -pole * dn * co - de * so;
            let y = -pole * dn * so + de * co;
            let lon = if dn == 0.0 && de == 0.0 {
                self.lon0
            } else {
                y.atan2(x)
            };
            return (pole * (std::f64::consts::FRAC_PI_2 - colat), wrap_lon(lon));
        }
        let mut lat = self.lat0 + dn / rm;
        let mut lon = self.lon0 + de / (rn * cos_lat0);
        // Past a pole (a flat Earth flown over it): back down the other side.
        use std::f64::consts::{FRAC_PI_2, PI};
        if lat > FRAC_PI_2 {
            lat = PI - lat;
            lon += PI;
        } else if lat < -FRAC_PI_2 {
            lat = -PI - lat;
            lon += PI;
        }
        (lat, wrap_lon(lon))
    }
}

/// The NED axes at a point and its height, from [`RotatingEarth::local`].
#[derive(Clone, Copy, Debug)]
pub struct Local {
    /// Height above the ellipsoid, m.
    pub h_m: f64,
    /// Cosine and sine of the geodetic latitude.
    pub cos_lat: f64,
    pub sin_lat: f64,
    /// C_IN: the local NED axes (columns north, east, down) in I axes.
    pub c_in: Matrix3<f64>,
}

/// A rotating Earth seen from the launch-centred inertial frame I: the NED axes of the release
/// point at t = 0, fixed in inertial space, origin at the tangent plane's origin at t = 0.
/// Positions `r` below are I coordinates (m); `r + centre_to_origin` is the position from the
/// Earth's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotatingEarth {
    pub earth: Earth,
    pub site: Site,
    /// Earth's centre to I's origin, I axes.
    pub centre_to_origin: Vector3<f64>,
    /// Unit polar axis (north), I axes.
    pub axis: Vector3<f64>,
    /// Earth's angular velocity, I axes.
    pub omega: Vector3<f64>,
    /// Unit vector from the axis toward the release meridian, I axes: the local frame's
    /// reference where the axis itself is reached (a pole), where east is undefined.
    pub meridian0: Vector3<f64>,
    /// Effective potential (gravitational and centrifugal) at I's origin, J/kg.
    pub potential0_j_per_kg: f64,
}

impl RotatingEarth {
    pub fn new(earth: Earth, site: Site) -> RotatingEarth {
        let c_ne0 = site.c_en0.transpose();
        let axis = c_ne0 * Vector3::z();
        let (so, co) = site.lon0.sin_cos();
        let mut re = RotatingEarth {
            earth,
            site,
            centre_to_origin: c_ne0 * site.origin_ecef,
            axis,
            omega: axis * earth.omega_rps,
            meridian0: c_ne0 * Vector3::new(co, so, 0.0),
            potential0_j_per_kg: 0.0,
        };
        re.potential0_j_per_kg = re.effective_potential_j_per_kg(&Vector3::zeros());
        re
    }

    /// Position from the Earth's centre, I axes.
    #[inline]
    pub fn centred(&self, r: &Vector3<f64>) -> Vector3<f64> {
        r + self.centre_to_origin
    }

    /// Height above the ellipsoid, m.
    #[inline]
    pub fn height_m(&self, r: &Vector3<f64>) -> f64 {
        let rc = self.centred(r);
        let z = rc.dot(&self.axis);
        let p = (rc - self.axis * z).norm();
        self.earth.meridian_geodetic(p, z).2
    }

    /// Height and local NED axes at `r`.
    #[inline]
    pub fn local(&self, r: &Vector3<f64>) -> Local {
        let rc = self.centred(r);
        let z = rc.dot(&self.axis);
        let rho = rc - self.axis * z;
        let p = rho.norm();
        let (cos_lat, sin_lat, h_m) = self.earth.meridian_geodetic(p, z);
        // Outward from the axis in the meridian plane (the release meridian on the axis).
        let out = if p > 1e-9 * self.earth.a_m {
            rho / p
        } else {
            self.meridian0
        };
        let east = self.axis.cross(&out);
        let down = -(out * cos_lat + self.axis * sin_lat);
        let north = east.cross(&down);
        Local {
            h_m,
            cos_lat,
            sin_lat,
            c_in: Matrix3::from_columns(&[north, east, down]),
        }
    }

    /// Gravitational acceleration at `r`, I axes.
    #[inline]
    pub fn gravitation(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.earth.gravitation(&self.centred(r), &self.axis)
    }

    /// Velocity of the Earth-fixed point at `r` (the air at rest on the Earth), I axes.
    #[inline]
    pub fn frame_velocity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.omega.cross(&self.centred(r))
    }

    /// Acceleration of air moving at `wind` (I axes) relative to the Earth at `r`, with that
    /// wind held constant relative to the Earth: centripetal plus Coriolis, I axes.
    #[inline]
    pub fn air_acceleration(&self, r: &Vector3<f64>, wind: &Vector3<f64>) -> Vector3<f64> {
        self.omega
            .cross(&(self.omega.cross(&self.centred(r)) + wind * 2.0))
    }

    /// Effective potential of gravity and the centrifugal force in the Earth-fixed frame,
    /// V - |omega x r|^2 / 2, J/kg, relative to its value at I's origin (on the terrain).
    pub fn effective_potential_j_per_kg(&self, r: &Vector3<f64>) -> f64 {
        let rc = self.centred(r);
        self.earth.potential_j_per_kg(&rc, &self.axis)
            - 0.5 * self.omega.cross(&rc).norm_squared()
            - self.potential0_j_per_kg
    }

    /// Rotation by the Earth's turn omega t about its axis (active), I axes.
    fn turn(&self, v: &Vector3<f64>, t: f64) -> Vector3<f64> {
        let (s, c) = (self.earth.omega_rps * t).sin_cos();
        let k = self.axis;
        v * c + k.cross(v) * s + k * (k.dot(v) * (1.0 - c))
    }

    /// ECEF position of `r` at time `t` since release.
    pub fn ecef(&self, r: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // Undo the Earth's turn: the Earth-fixed point that is at r at t was at
        // turn(r, -t) at t = 0, when I's axes were the release NED's.
        self.site.c_en0 * self.turn(&self.centred(r), -t)
    }

    /// Coordinates of `r` at time `t` in the release point's Earth-fixed tangent plane
    /// (north, east, down from its origin, the release point at (north0, east0, -alt)).
    pub fn plane(&self, r: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.turn(&self.centred(r), -t) - self.centre_to_origin
    }

    /// Geodetic latitude, longitude (rad) and height (m) of `r` at time `t`.
    pub fn geodetic(&self, r: &Vector3<f64>, t: f64) -> (f64, f64, f64) {
        self.earth.ecef_to_geodetic(&self.ecef(r, t))
    }

    /// Angular velocity of the local NED frame relative to the Earth (the transport rate),
    /// NED axes, for a velocity `v_ned` relative to the Earth at `local`.
    pub fn transport_rate_ned(&self, local: &Local, v_ned: &Vector3<f64>) -> Vector3<f64> {
        let lat = local.sin_lat.atan2(local.cos_lat);
        let (m, n) = self.earth.radii_m(lat);
        let (rm, rn) = (m + local.h_m, n + local.h_m);
        Vector3::new(
            v_ned.y / rn,
            -v_ned.x / rm,
            -v_ned.y * local.sin_lat / (local.cos_lat.max(1e-12) * rn),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn geodetic_round_trip() {
        let e = Earth::wgs84();
        let mut worst_h = 0.0_f64;
        let mut worst_lat = 0.0_f64;
        for i in 0..=36 {
            let lat = (-90.0 + 5.0 * i as f64).to_radians();
            for lon_deg in [-179.0, -90.0, 0.0, 37.0, 180.0] {
                let lon = f64::to_radians(lon_deg);
                for h in [-500.0, 0.0, 1.0, 9144.0, 30_000.0, 120_000.0] {
                    let r = e.geodetic_to_ecef(lat, lon, h);
                    let (lat2, lon2, h2) = e.ecef_to_geodetic(&r);
                    worst_h = worst_h.max((h2 - h).abs());
                    worst_lat = worst_lat.max((lat2 - lat).abs());
                    if lat.abs() < FRAC_PI_2 - 1e-9 {
                        let dl = wrap_lon(lon2 - lon).abs();
                        assert!(dl < 1e-14, "lon {lon_deg} at lat {lat}: {dl}");
                    }
                }
            }
        }
        assert!(worst_h < 1e-6, "height round trip {worst_h} m");
        assert!(worst_lat < 1e-13, "latitude round trip {worst_lat} rad");
    }

    #[test]
    fn ecef_of_known_points() {
        let e = Earth::wgs84();
        // Equator and pole: the axes.
        let r = e.geodetic_to_ecef(0.0, 0.0, 9144.0);
        assert!((r - Vector3::new(WGS84_A_M + 9144.0, 0.0, 0.0)).norm() < 1e-9);
        let r = e.geodetic_to_ecef(FRAC_PI_2, 0.3, 100.0);
        assert!(r.x.abs() < 1e-9 && r.y.abs() < 1e-9);
        assert!((r.z - (e.b_m + 100.0)).abs() < 1e-9);
        // WGS-84 polar radius.
        assert!((e.b_m - 6_356_752.314_245).abs() < 1e-6);
        // The NESC case 1 initial ECEF x: 2.09556463253e7 ft.
        assert!((r_ft(&e.geodetic_to_ecef(0.0, 0.0, 9144.0)).x - 2.09556463253e7).abs() < 1e-3);
    }

    fn r_ft(r: &Vector3<f64>) -> Vector3<f64> {
        r / 0.3048
    }

    #[test]
    fn radii_of_curvature() {
        let e = Earth::wgs84();
        let (m0, n0) = e.radii_m(0.0);
        assert!((n0 - WGS84_A_M).abs() < 1e-9);
        assert!((m0 - WGS84_A_M * (1.0 - e.e2)).abs() < 1e-9);
        let (mp, np) = e.radii_m(FRAC_PI_2);
        assert!((mp - np).abs() < 1e-6, "equal at the pole");
        // M is the meridian arc per radian: compare with the ECEF arc over a small step.
        for lat_deg in [0.0, 30.0, 60.0, 89.0] {
            let lat = f64::to_radians(lat_deg);
            let d = 1e-6;
            let arc = (e.geodetic_to_ecef(lat + d, 0.0, 0.0)
                - e.geodetic_to_ecef(lat - d, 0.0, 0.0))
            .norm()
                / (2.0 * d);
            let (m, n) = e.radii_m(lat);
            assert!((arc - m).abs() < 1e-3, "{lat_deg}: {arc} vs {m}");
            // N cos(lat) is the parallel's radius.
            let r = e.geodetic_to_ecef(lat, 0.0, 0.0);
            assert!((r.x - n * lat.cos()).abs() < 1e-6);
        }
    }

    #[test]
    fn gravitation_is_minus_the_potential_gradient() {
        let e = Earth::wgs84();
        let k = Vector3::new(0.3, -0.2, 0.9).normalize();
        for r in [
            Vector3::new(6.4e6, 1.0e5, -3.0e5),
            Vector3::new(1.0e6, 2.0e6, 5.9e6),
            Vector3::new(-4.0e6, 3.5e6, 3.0e6),
        ] {
            let g = e.gravitation(&r, &k);
            let d = 1.0;
            for i in 0..3 {
                let mut dr = Vector3::zeros();
                dr[i] = d;
                let grad = (e.potential_j_per_kg(&(r + dr), &k)
                    - e.potential_j_per_kg(&(r - dr), &k))
                    / (2.0 * d);
                assert!((g[i] + grad).abs() < 1e-8, "{i}: {} vs {}", g[i], -grad);
            }
        }
        // The NESC case 1 local gravity at 30 000 ft over the equator, tools 03 to 06:
        // 32.1065359519 ft/s^2 (tool 01 32.1065364063, tool 02 32.10653699).
        let r = e.geodetic_to_ecef(0.0, 0.0, 9144.0);
        let g = e.gravitation(&r, &Vector3::z()).norm() / 0.3048;
        assert!((g - 32.106_535_951_9).abs() < 1e-8, "{g}");
    }

    #[test]
    fn local_axes_of_the_rotating_earth() {
        let e = Earth::wgs84();
        let site = Site::new(e, 0.7, -1.2, 250.0, 3000.0, 100.0, -40.0);
        let re = RotatingEarth::new(e, site);
        // The release point: I coordinates (north0, east0, -alt), its height, NED = I.
        let r0 = Vector3::new(100.0, -40.0, -3000.0);
        let l = re.local(&r0);
        assert!((l.h_m - 3250.0).abs() < 1e-6, "{}", l.h_m);
        assert!((l.c_in - Matrix3::identity()).norm() < 1e-12);
        let (lat, lon, h) = re.geodetic(&r0, 0.0);
        assert!((lat - 0.7).abs() < 1e-13 && (lon + 1.2).abs() < 1e-13);
        assert!((h - 3250.0).abs() < 1e-6);
        // An hour later the Earth-fixed release point has moved in I, not on the Earth.
        let t = 3600.0;
        let moved = re.turn(&re.centred(&r0), t) - re.centre_to_origin;
        let (lat, lon, h) = re.geodetic(&moved, t);
        assert!((lat - 0.7).abs() < 1e-12 && (lon + 1.2).abs() < 1e-12);
        assert!((h - 3250.0).abs() < 1e-6);
        assert!((re.plane(&moved, t) - r0).norm() < 1e-6);
        // Orthonormal, right-handed local axes.
        let l = re.local(&(moved + Vector3::new(5e4, 2e4, -1e3)));
        assert!((l.c_in.transpose() * l.c_in - Matrix3::identity()).norm() < 1e-12);
        assert!((l.c_in.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_lat_lon_is_exact_to_first_order() {
        let e = Earth::wgs84();
        for lat_deg in [0.0, 35.0, -62.0] {
            let lat0 = f64::to_radians(lat_deg);
            let site = Site::new(e, lat0, 0.5, 1200.0, 5000.0, 10.0, 20.0);
            let (lat, lon) = site.flat_lat_lon(10.0 + 1014.0, 20.0);
            assert_eq!(lon, 0.5);
            // The meridian arc at the terrain's height from lat0 to lat, by quadrature.
            let n = 200;
            let arc: f64 = (0..n)
                .map(|i| {
                    let l = lat0 + (lat - lat0) * (i as f64 + 0.5) / n as f64;
                    (e.radii_m(l).0 + 1200.0) * (lat - lat0) / n as f64
                })
                .sum();
            assert!((arc - 1014.0).abs() < 1e-3, "{lat_deg}: {arc}");
            let (lat_e, lon_e) = site.flat_lat_lon(10.0, 20.0 + 1014.0);
            assert_eq!(lat_e, lat0);
            let (_, nr) = e.radii_m(lat0);
            let along = (lon_e - 0.5) * (nr + 1200.0) * lat0.cos();
            assert!((along - 1014.0).abs() < 1e-9, "{along}");
        }
        // At the north pole: 1 km toward the meridian 90 deg E is that meridian.
        let site = Site::new(e, FRAC_PI_2, 0.0, 0.0, 100.0, 0.0, 0.0);
        let (lat, lon) = site.flat_lat_lon(0.0, 1000.0);
        assert!((lon - FRAC_PI_2).abs() < 1e-12, "{lon}");
        assert!(lat < FRAC_PI_2 && lat > FRAC_PI_2 - 2e-4);
    }
}
