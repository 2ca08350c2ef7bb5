//! `spermsim resistance`: the 6×6 grand resistance matrix of a head or an ellipsoid, in
//! unbounded fluid or near a no-slip wall.
//!
//! The matrix is in SI (N·s/m, N·s, N·m·s) about the body's centroid in body axes (x the long
//! axis towards the tip, y the width, z the thickness); rows Fx, Fy, Fz, Tx, Ty, Tz are the
//! force and torque the fluid resists with, columns Ux, Uy, Uz, Ωx, Ωy, Ωz the motion. With
//! `--wall-height-um H` the centroid is H above a no-slip wall z = 0 whose normal is the body
//! z axis (a head lies flat on it): regularised Blakelets (`spermsim::hydro::wall`), or for a
//! sphere with `--method exact` the bispherical series (`spermsim::hydro::sphere_wall`).

use anyhow::{anyhow, bail, Result};
use clap::{Args as ClapArgs, ValueEnum};
use glam::DVec3;
use serde::Serialize;
use spermsim::hydro::resistance::{ellipsoid_resistance, exact_ellipsoid, head_resistance};
use spermsim::hydro::sphere_wall::exact_sphere_near_wall;
use spermsim::hydro::stokeslet::{StokesletParams, DEFAULT_EPSILON_RATIO, DEFAULT_FORCE_POINTS};
use spermsim::hydro::wall::{
    ellipsoid_in_channel, ellipsoid_near_wall, head_in_channel, head_near_wall,
};
use spermsim::hydro::Resistance;
use spermsim::units::{um, SALINE_VISCOSITY_PA_S};
use std::path::PathBuf;

/// Which body.
#[derive(Debug, Clone, ClapArgs)]
#[group(required = true, multiple = false)]
pub struct Body {
    /// Preset cell: id A–O or slug (`normal`, `asymmetric-flat`, …); its head is used.
    #[arg(long, value_name = "ID")]
    pub preset: Option<String>,
    /// Cell file (TOML); its head is used.
    #[arg(long, value_name = "FILE")]
    pub cell: Option<PathBuf>,
    /// Ellipsoid semi-axes along x, y, z in µm, e.g. `2.1,1.425,0.75`.
    #[arg(long, value_name = "A1,A2,A3", allow_hyphen_values = true)]
    pub ellipsoid: Option<String>,
    /// Sphere radius in µm.
    #[arg(long, value_name = "R_UM", allow_hyphen_values = true)]
    pub sphere: Option<f64>,
}

/// How the matrix is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Nearest-neighbour regularised Stokeslets, extrapolated to ε → 0.
    Stokeslet,
    /// Oberbeck/Jeffery closed form (ellipsoids and spheres only).
    Exact,
}

/// Arguments of `spermsim resistance`.
#[derive(Debug, Clone, ClapArgs)]
pub struct Args {
    #[command(flatten)]
    /// The body.
    pub body: Body,
    /// Method.
    #[arg(long, value_enum, default_value_t = MethodArg::Stokeslet)]
    pub method: MethodArg,
    /// Number of surface force points (the nearest geodesic count 10n²+2 is used); 42 … 4000
    /// (the dense system has 3N unknowns: 4000 points need ≈ 2 GiB and a minute).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_FORCE_POINTS)]
    pub points: usize,
    /// Regularisation ε relative to the body thickness scale 3V/A; admissible 0.001 … 0.2
    /// (above 0.2 the extrapolation to ε → 0 fails; below, the quadrature grows as 1/ε²).
    #[arg(
        long,
        value_name = "RATIO",
        default_value_t = DEFAULT_EPSILON_RATIO,
        allow_hyphen_values = true
    )]
    pub epsilon_ratio: f64,
    /// Viscosity in Pa·s (SI); default saline at 25 °C. `--viscosity-mpa-s` gives it in mPa·s,
    /// the unit of every other spermsim interface.
    #[arg(
        long,
        conflicts_with = "viscosity_mpa_s",
        value_name = "PA_S",
        default_value_t = SALINE_VISCOSITY_PA_S,
        allow_hyphen_values = true
    )]
    pub viscosity: f64,
    /// Viscosity in mPa·s (saline at 25 °C: 1.02), instead of `--viscosity` in Pa·s.
    #[arg(long, value_name = "MPA_S", allow_hyphen_values = true)]
    pub viscosity_mpa_s: Option<f64>,
    /// Put the body's centroid this many µm above a no-slip wall at z = 0 (body z normal to
    /// the wall).
    #[arg(long, value_name = "H_UM", allow_hyphen_values = true)]
    pub wall_height_um: Option<f64>,
    /// With `--wall-height-um`: a second no-slip wall at z = D µm, the body in the channel
    /// between them (the channel kernel: both walls' Blakelet images and their mutual
    /// reflections; `--method stokeslet` only).
    #[arg(
        long,
        value_name = "D_UM",
        allow_hyphen_values = true,
        requires = "wall_height_um"
    )]
    pub channel_depth_um: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The JSON document printed with `--json` (field order as documented).
#[derive(Debug, Serialize)]
struct Output<'a> {
    matrix: [[f64; 6]; 6],
    method: &'a str,
    points: Option<usize>,
    epsilon_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wall_height_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    channel_depth_m: Option<f64>,
}

fn parse_axes(text: &str) -> Result<DVec3> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let bad = || {
        anyhow!(
            "--ellipsoid `{text}`: expected three positive semi-axes in µm, like 2.1,1.425,0.75"
        )
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut a = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        a[k] = p.parse::<f64>().map_err(|_| bad())?;
        if !(a[k].is_finite() && a[k] > 0.0) {
            return Err(bad());
        }
    }
    Ok(DVec3::from_array(a.map(um)))
}

/// Run the subcommand: compute, then print a table or JSON on stdout.
pub fn run(args: &Args) -> Result<()> {
    let (matrix, points, eps, label) = compute(args)?;
    if args.json {
        let out = Output {
            matrix: matrix.matrix,
            method: match args.method {
                MethodArg::Stokeslet => "stokeslet",
                MethodArg::Exact => "exact",
            },
            points,
            epsilon_m: eps,
            wall_height_m: args.wall_height_um.map(um),
            channel_depth_m: args.channel_depth_um.map(um),
        };
        crate::stdout::print(&(serde_json::to_string(&out)? + "\n"))
    } else {
        crate::stdout::print(&table(&matrix, args, points, eps, &label))
    }
}

impl Args {
    /// The viscosity (Pa·s) from `--viscosity` or `--viscosity-mpa-s`, checked.
    pub fn viscosity_pa_s(&self) -> Result<f64> {
        let (mu, option, unit, shown) = match self.viscosity_mpa_s {
            Some(m) => (m * 1e-3, "--viscosity-mpa-s", "mPa·s", m),
            None => (self.viscosity, "--viscosity", "Pa·s", self.viscosity),
        };
        if !(mu.is_finite() && mu > 0.0) {
            bail!("{option} {shown}: must be a positive, finite viscosity in {unit}");
        }
        // The one fluid check and its one limit.
        let fluid = spermsim::scenario::Fluid::named(mu, option).map_err(cli_err)?;
        Ok(fluid.viscosity_pa_s())
    }
}

/// A library error with its field named as the command-line option it came from.
fn cli_err(e: spermsim::Error) -> anyhow::Error {
    let msg = e.to_string();
    let msg = [
        ("`points`", "`--points`"),
        ("`epsilon_ratio`", "`--epsilon-ratio`"),
        ("`viscosity_pa_s`", "`--viscosity`"),
    ]
    .iter()
    .fold(msg, |m, (from, to)| m.replacen(from, to, 1));
    anyhow!("{msg}")
}

/// Compute the matrix: (R, force points, ε, description of the body).
pub fn compute(args: &Args) -> Result<(Resistance, Option<usize>, Option<f64>, String)> {
    let b = &args.body;
    let axes = match (&b.ellipsoid, b.sphere) {
        (Some(t), _) => Some(parse_axes(t)?),
        (None, Some(r)) => {
            if !(r.is_finite() && r > 0.0) {
                bail!("--sphere {r}: the radius must be a positive number of µm");
            }
            Some(DVec3::splat(um(r)))
        }
        _ => None,
    };
    let wall = match args.wall_height_um {
        Some(h) if !(h.is_finite() && h > 0.0) => {
            bail!("--wall-height-um {h}: the centroid's height above the wall must be a positive number of µm")
        }
        Some(h) => Some(um(h)),
        None => None,
    };
    let depth = match args.channel_depth_um {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            bail!("--channel-depth-um {d}: the channel's depth must be a positive number of µm")
        }
        Some(d) if args.wall_height_um.is_some_and(|h| h >= d) => bail!(
            "--wall-height-um {}: must be below the upper wall at --channel-depth-um {d}",
            args.wall_height_um.unwrap_or(f64::NAN)
        ),
        Some(_) if args.method == MethodArg::Exact => {
            bail!("--method exact has no channel: use --method stokeslet with --channel-depth-um")
        }
        Some(d) => Some(um(d)),
        None => None,
    };
    let params = StokesletParams {
        force_points: args.points,
        epsilon_ratio: args.epsilon_ratio,
        ..Default::default()
    };
    let viscosity = args.viscosity_pa_s()?;
    if args.method == MethodArg::Stokeslet {
        // Before anything is built: a bad --points or --epsilon-ratio costs nothing.
        params.validate().map_err(cli_err)?;
    }
    // A body that reaches the wall is the user's --wall-height-um, not a numerical failure.
    let near = |e: spermsim::Error| -> anyhow::Error {
        match e {
            spermsim::Error::InvalidParameter {
                ref field, ref why, ..
            } if field == "height_m" => {
                anyhow!(
                    "--wall-height-um {}: {why}",
                    args.wall_height_um.unwrap_or(f64::NAN)
                )
            }
            spermsim::Error::InvalidParameter {
                ref field, ref why, ..
            } if field == "depth_m" => {
                anyhow!(
                    "--channel-depth-um {}: {why}",
                    args.channel_depth_um.unwrap_or(f64::NAN)
                )
            }
            e => cli_err(e),
        }
    };
    match axes {
        Some(a) => {
            let label = format!(
                "ellipsoid, semi-axes {} × {} × {} µm",
                a.x * 1e6,
                a.y * 1e6,
                a.z * 1e6
            );
            let label = with_wall(label, wall, depth);
            match (args.method, wall) {
                (MethodArg::Exact, None) => Ok((
                    exact_ellipsoid(a, viscosity).map_err(cli_err)?,
                    None,
                    None,
                    label,
                )),
                (MethodArg::Exact, Some(h)) => {
                    if a.x != a.y || a.y != a.z {
                        bail!(
                            "--method exact with --wall-height-um applies only to spheres (--sphere); use --method stokeslet for an ellipsoid near a wall"
                        );
                    }
                    if h <= a.x {
                        bail!(
                            "--wall-height-um {}: a sphere of radius {} µm whose centre is that high would touch or cross the wall",
                            h * 1e6,
                            a.x * 1e6
                        );
                    }
                    Ok((
                        exact_sphere_near_wall(a.x, h, viscosity).map_err(cli_err)?,
                        None,
                        None,
                        label,
                    ))
                }
                (MethodArg::Stokeslet, None) => {
                    let s = ellipsoid_resistance(a, &params, viscosity).map_err(cli_err)?;
                    Ok((s.resistance, Some(s.force_points), Some(s.epsilon_m), label))
                }
                (MethodArg::Stokeslet, Some(h)) => {
                    let s = match depth {
                        None => ellipsoid_near_wall(a, &params, h, viscosity),
                        Some(d) => ellipsoid_in_channel(a, &params, h, d, viscosity),
                    }
                    .map_err(near)?;
                    Ok((s.resistance, Some(s.force_points), Some(s.epsilon_m), label))
                }
            }
        }
        None => {
            let cell = crate::input::cell_from_args(b.preset.as_deref(), b.cell.as_deref())?;
            let label = with_wall(format!("head of cell `{}`", cell.name), wall, depth);
            if args.method == MethodArg::Exact {
                bail!(
                    "--method exact applies only to ellipsoids (--ellipsoid or --sphere); the head of cell `{}` is not an ellipsoid, use --method stokeslet",
                    cell.name
                );
            }
            let s = match wall {
                None => head_resistance(&cell.head, &params, viscosity).map_err(cli_err)?,
                Some(h) => match depth {
                    None => head_near_wall(&cell.head, &params, h, viscosity),
                    Some(d) => head_in_channel(&cell.head, &params, h, d, viscosity),
                }
                .map_err(near)?,
            };
            Ok((s.resistance, Some(s.force_points), Some(s.epsilon_m), label))
        }
    }
}

fn with_wall(label: String, wall: Option<f64>, depth: Option<f64>) -> String {
    match (wall, depth) {
        (None, _) => label,
        (Some(h), None) => format!(
            "{label}, centroid {} µm above a no-slip wall at z = 0",
            h * 1e6
        ),
        (Some(h), Some(d)) => format!(
            "{label}, centroid {} µm above the lower wall of a channel between no-slip walls at z = 0 and z = {} µm",
            h * 1e6,
            d * 1e6
        ),
    }
}

fn table(
    r: &Resistance,
    args: &Args,
    points: Option<usize>,
    eps: Option<f64>,
    label: &str,
) -> String {
    let mut s = String::new();
    s += &format!("Grand resistance matrix of the {label}\n");
    s += "about the centroid, body axes (x long axis to the tip, y width, z thickness)\n";
    if args.channel_depth_um.is_some() {
        s += "the walls are the planes z = 0 and z = D: x and y along them, z their normal\n";
    } else if args.wall_height_um.is_some() {
        s += "the wall is the plane z = 0: x and y along it, z its normal\n";
    }
    let kernel = if args.channel_depth_um.is_some() {
        "regularised Blakelets of both walls and their mutual reflections (channel kernel)"
    } else if args.wall_height_um.is_some() {
        "regularised Blakelets"
    } else {
        "regularised Stokeslets"
    };
    match (points, eps) {
        (Some(n), Some(e)) => {
            s += &format!(
                "method: {kernel} (nearest-neighbour, extrapolated to ε → 0), {n} force points, ε = {:.4} µm\n",
                e * 1e6
            )
        }
        _ if args.wall_height_um.is_some() => {
            s += "method: exact (Brenner 1961; O'Neill 1964; Dean & O'Neill 1963; Jeffery 1915)\n"
        }
        _ => s += "method: exact (Oberbeck/Jeffery)\n",
    }
    let mu = args.viscosity_pa_s().unwrap_or(args.viscosity);
    s += &format!("viscosity: {} mPa·s ({mu} Pa·s)\n", mu * 1e3);
    s += "rows: force (N) and torque (N·m) the fluid resists with; columns: U (m/s), Ω (rad/s)\n";
    s += "units: F–U N·s/m, F–Ω and T–U N·s, T–Ω N·m·s\n\n";
    let cols = ["Ux", "Uy", "Uz", "Ωx", "Ωy", "Ωz"];
    let rows = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"];
    s += &format!("{:>4}", "");
    for c in cols {
        s += &format!("{c:>13}");
    }
    s += "\n";
    for (i, row) in r.matrix.iter().enumerate() {
        s += &format!("{:>4}", rows[i]);
        for v in row {
            s += &format!("{v:>13.4e}");
        }
        s += "\n";
    }
    s
}
