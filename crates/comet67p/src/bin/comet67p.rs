//! `comet67p`: the paper's Section 5 inversion from the command line.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use comet67p::{
    summarise, summarise_composition, write_figure, BounceDensity, CometError, CometParams,
    CometSummary, CompositionSummary, IceM0, Inversion, InversionRow, PebbleComposition,
};

/// Comet pebble inversion (Tatsuuma et al. 2025, Section 5): tensile strength and bulk density
/// -> contact radius, collision velocity, self-gravity pressure and bouncing-limited pebble size.
#[derive(Debug, Parser)]
#[command(name = "comet67p", version)]
struct Cli {
    #[command(flatten)]
    params: ParamArgs,
    #[command(subcommand)]
    command: Command,
}

/// Comet inputs: a params JSON file, then flags that override single fields.
#[derive(Debug, Args)]
struct ParamArgs {
    /// Params JSON file (fields of CometParams; missing fields keep the 67P defaults).
    #[arg(long, global = true, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Lower end of the T_agg range (Pa).
    #[arg(long, global = true)]
    t_agg_min_pa: Option<f64>,
    /// Upper end of the T_agg range (Pa).
    #[arg(long, global = true)]
    t_agg_max_pa: Option<f64>,
    /// Bulk density of the comet (g/cm^3).
    #[arg(long, global = true)]
    bulk_density_g_cm3: Option<f64>,
    /// Diameter of the comet for the central pressure (km).
    #[arg(long, global = true)]
    diameter_km: Option<f64>,
    /// Ice-mantle monomer material: preset name or material JSON file.
    #[arg(long, global = true)]
    ice_material: Option<String>,
    /// Silicate monomer material: preset name or material JSON file.
    #[arg(long, global = true)]
    silicate_material: Option<String>,
    /// Monomer radius r0 for both compositions (cm).
    #[arg(long, global = true)]
    r0_cm: Option<f64>,
    /// Density in m0 of ice pebbles: the ice+silicate mix or pure ice.
    #[arg(long, global = true, value_enum)]
    ice_m0: Option<IceM0>,
    /// Density converting m_bounce to r_bounce: each composition's own, or ice+silicate for both.
    #[arg(long, global = true, value_enum)]
    bounce_density: Option<BounceDensity>,
    /// Upper end of the evaluated phi_p range (v0 diverges at phi_max).
    #[arg(long, global = true)]
    phi_p_cap: Option<f64>,
    /// Contact-model constant C (default: the contact model's fiducial 1.5).
    #[arg(long, global = true)]
    contact_c: Option<f64>,
    /// Velocity the summary compares v0 with (cm/s).
    #[arg(long, global = true)]
    v0_threshold_cm_s: Option<f64>,
}

impl ParamArgs {
    fn resolve(&self) -> Result<CometParams, CometError> {
        let mut p = match &self.params {
            Some(path) => CometParams::from_json_file(path)?,
            None => CometParams::default(),
        };
        macro_rules! set {
            ($($field:ident),*) => { $( if let Some(v) = &self.$field { p.$field = v.clone(); } )* };
        }
        set!(
            t_agg_min_pa,
            t_agg_max_pa,
            bulk_density_g_cm3,
            diameter_km,
            ice_material,
            silicate_material,
            ice_m0,
            bounce_density,
            phi_p_cap,
            v0_threshold_cm_s
        );
        if self.r0_cm.is_some() {
            p.r0_cm = self.r0_cm;
        }
        if self.contact_c.is_some() {
            p.contact_c = self.contact_c;
        }
        p.validate()?;
        Ok(p)
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Rows {phi_p, a_over_rp, v0_cm_s, p_comp_pa, p_cp_pa, r_bounce_um} over the allowed phi_p
    /// range (CSV without --json).
    Table {
        /// Pebble composition.
        #[arg(long)]
        material: String,
        /// Comet tensile strength T_agg (Pa).
        #[arg(long, allow_negative_numbers = true)]
        t_agg_pa: f64,
        /// Number of phi_p points, both ends included: 2 to 100000
        /// (contact_model::MAX_CURVE_POINTS).
        #[arg(long, default_value_t = 25)]
        points: usize,
        /// JSON array instead of CSV.
        #[arg(long)]
        json: bool,
    },
    /// One row at a given phi_p.
    Point {
        /// Pebble composition.
        #[arg(long)]
        material: String,
        /// Comet tensile strength T_agg (Pa).
        #[arg(long, allow_negative_numbers = true)]
        t_agg_pa: f64,
        /// Microscopic filling factor of the pebbles.
        #[arg(long, allow_negative_numbers = true)]
        phi_p: f64,
        /// JSON instead of CSV.
        #[arg(long)]
        json: bool,
    },
    /// The paper's headline numbers for both compositions (or one).
    Summary {
        /// Only this composition.
        #[arg(long)]
        material: Option<String>,
        /// JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Draw the paper's Fig. 7 as SVG.
    Figure {
        /// Output SVG file (written atomically).
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the effective params as JSON (a template for another comet).
    Params,
}

#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Comet(#[from] CometError),
    #[error("cannot write output: {0}")]
    Io(#[from] std::io::Error),
    #[error("cannot encode JSON: {0}")]
    Json(#[from] serde_json::Error),
}

const CSV_HEADER: &str = "phi_p,a_over_rp,v0_cm_s,p_comp_pa,p_cp_pa,r_bounce_um";

fn csv_row(r: &InversionRow) -> String {
    format!(
        "{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
        r.phi_p, r.a_over_rp, r.v0_cm_s, r.p_comp_pa, r.p_cp_pa, r.r_bounce_um
    )
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "none".into(), |v| format!("{v:.4}"))
}

fn write_composition(out: &mut impl Write, m: &CompositionSummary) -> std::io::Result<()> {
    writeln!(out, "[{}]", m.material)?;
    writeln!(
        out,
        "  rho_0 = {:.4} g/cm^3 (m0 with {:.4}, r_bounce with {:.4})",
        m.rho0_g_cm3, m.m0_density_g_cm3, m.r_bounce_density_g_cm3
    )?;
    writeln!(
        out,
        "  phi_p range (Eq. 21): {:.4} < phi_p < {:.4}; evaluated up to {}",
        m.phi_p_min, m.phi_p_max, m.phi_p_cap
    )?;
    writeln!(
        out,
        "  a/r_p over T_agg and phi_p: {:.4} - {:.4}",
        m.a_over_rp_min, m.a_over_rp_max
    )?;
    writeln!(
        out,
        "  largest phi_p with v0 < {} cm/s for every T_agg: {}",
        m.v0_threshold_cm_s,
        opt(m.phi_p_max_v0_below_threshold)
    )?;
    writeln!(
        out,
        "  largest r_bounce: {:.1} um at phi_p = {:.4}, T_agg = {} Pa",
        m.r_bounce_max_um, m.r_bounce_max_at_phi_p, m.r_bounce_max_at_t_agg_pa
    )?;
    for t in &m.per_t_agg {
        writeln!(
            out,
            "  T_agg = {} Pa: a/r_p {:.4} - {:.4}; v0 {:.3e} - {:.3e} cm/s; phi_p(v0 < {}) <= {}; \
             P_comp = P_c,p at phi_p = {}; r_bounce <= {:.1} um",
            t.t_agg_pa,
            t.a_over_rp_at_phi_p_cap,
            t.a_over_rp_at_phi_p_min,
            t.v0_cm_s_at_phi_p_min,
            t.v0_cm_s_at_phi_p_cap,
            m.v0_threshold_cm_s,
            opt(t.phi_p_max_v0_below_threshold),
            opt(t.phi_p_p_comp_equals_p_cp),
            t.r_bounce_max_um
        )?;
    }
    Ok(())
}

fn write_summary_text(out: &mut impl Write, s: &CometSummary) -> std::io::Result<()> {
    writeln!(
        out,
        "{}: rho_bulk = {} g/cm^3, D = {} km, T_agg = {} - {} Pa",
        s.params.name,
        s.params.bulk_density_g_cm3,
        s.params.diameter_km,
        s.params.t_agg_min_pa,
        s.params.t_agg_max_pa
    )?;
    writeln!(
        out,
        "P_c (Eq. 24) = {:.1} Pa (P_c = 100 Pa needs D = {:.3} km)",
        s.p_c_pa, s.diameter_for_p_c_100_pa_km
    )?;
    for m in &s.materials {
        write_composition(out, m)?;
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), CliError> {
    let params = cli.params.resolve()?;
    // Built in memory, then written once through the workspace's stdout writer (a closed
    // reader such as `| head` ends the process quietly there).
    let mut out: Vec<u8> = Vec::new();
    match cli.command {
        Command::Table {
            material,
            t_agg_pa,
            points,
            json,
        } => {
            let composition: PebbleComposition = material.parse()?;
            let rows = Inversion::new(&params, composition)?.table(t_agg_pa, points)?;
            if json {
                serde_json::to_writer_pretty(&mut out, &rows)?;
                writeln!(out)?;
            } else {
                writeln!(out, "{CSV_HEADER}")?;
                for r in &rows {
                    writeln!(out, "{}", csv_row(r))?;
                }
            }
        }
        Command::Point {
            material,
            t_agg_pa,
            phi_p,
            json,
        } => {
            let composition: PebbleComposition = material.parse()?;
            let row = Inversion::new(&params, composition)?.evaluate(t_agg_pa, phi_p)?;
            if json {
                serde_json::to_writer_pretty(&mut out, &row)?;
                writeln!(out)?;
            } else {
                writeln!(out, "{CSV_HEADER}\n{}", csv_row(&row))?;
            }
        }
        Command::Summary { material, json } => match material {
            Some(name) => {
                let m = summarise_composition(&params, name.parse()?)?;
                if json {
                    serde_json::to_writer_pretty(&mut out, &m)?;
                    writeln!(out)?;
                } else {
                    write_composition(&mut out, &m)?;
                }
            }
            None => {
                let s = summarise(&params)?;
                if json {
                    serde_json::to_writer_pretty(&mut out, &s)?;
                    writeln!(out)?;
                } else {
                    write_summary_text(&mut out, &s)?;
                }
            }
        },
        Command::Figure { out: path } => {
            write_figure(&params, &path)?;
            writeln!(out, "wrote {}", path.display())?;
        }
        Command::Params => {
            serde_json::to_writer_pretty(&mut out, &params)?;
            writeln!(out)?;
        }
    }
    jkr_contact::stdout::write_bytes(&out);
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("comet67p: error: {e}");
            ExitCode::FAILURE
        }
    }
}
