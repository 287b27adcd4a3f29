//! `contact-model`: the analytic pebble-contact model on the command line (docs/contact-model.md).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serde_json::json;

use contact_model::data::{fit_points, read_row_extras, read_rows, select_points, write_rows_csv};
use contact_model::fit::log_grid;
use contact_model::montecarlo::PAPER_N_PAR;
use contact_model::{
    fit_c, fit_c2, fit_c_con, mc_error, mc_table, plot, synthetic_rows, ContactModel, FitOptions,
    FitPoint, FitTarget, Material, Model, ModelError, Selection, Sigma2Curve, SyntheticSpec,
    C2_DEFAULT, C_CON_DEFAULT,
};

#[derive(Parser, Debug)]
#[command(
    name = "contact-model",
    version,
    about = "Analytic contact-surface model of colliding pebbles (Tatsuuma et al. 2025, Sect. 3, App. A-D)"
)]
struct Cli {
    /// Print JSON (units in the key names) instead of text.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Args, Debug, Clone)]
struct ModelArgs {
    /// Material: `ice`, `silicate` or a material JSON file.
    #[arg(long)]
    material: String,
    /// Initial filling factor phi_s, in (0, sqrt(2) pi/6).
    #[arg(long = "phi-s", allow_negative_numbers = true)]
    phi_s: f64,
    /// Compression constant: C (model 1, default 1.5) or C_2 (model 2, default 7.1).
    #[arg(long, allow_negative_numbers = true)]
    c: Option<f64>,
    /// C_con of Eq. 15 (default 0.72).
    #[arg(long = "c-con", allow_negative_numbers = true)]
    c_con: Option<f64>,
    /// Model 1 (C a^3, paper Eq. 6/14) or model 2 (C_2 a^2 delta, Appendix A).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    model: u8,
}

impl ModelArgs {
    fn build(&self) -> Result<ContactModel, ModelError> {
        let material = Material::from_name_or_file(&self.material)?;
        // Derived constants that overflow from finite inputs are an error, not `null` output.
        material.constants()?;
        let model = if self.model == 2 {
            Model::Two
        } else {
            Model::One
        };
        let c = self.c.unwrap_or(model.default_constant());
        let mut m = ContactModel::new(&material, self.phi_s)?.with_model_and_c(model, c)?;
        if let Some(c) = self.c_con {
            m = m.with_c_con(c)?;
        }
        Ok(m)
    }
}

#[derive(Args, Debug, Clone)]
struct SelectArgs {
    /// Use only rows with v0 >= this (cm/s).
    #[arg(long = "v0-min", allow_negative_numbers = true)]
    v0_min: Option<f64>,
    /// Use only rows with v0 <= this (cm/s).
    #[arg(long = "v0-max", allow_negative_numbers = true)]
    v0_max: Option<f64>,
    /// Use only rows of this material (as written in the file).
    #[arg(long = "material")]
    material: Option<String>,
    /// Use only rows with at least this many monomers per pebble.
    #[arg(long = "n-p-min")]
    n_p_min: Option<u64>,
    /// Use only rows with at most this many monomers per pebble.
    #[arg(long = "n-p-max")]
    n_p_max: Option<u64>,
    /// Use only rows with this phi_s.
    #[arg(long = "phi-s", allow_negative_numbers = true)]
    phi_s: Option<f64>,
}

impl SelectArgs {
    fn selection(&self) -> Selection {
        Selection {
            v0_min_cm_s: self.v0_min,
            v0_max_cm_s: self.v0_max,
            material: self.material.clone(),
            n_p_min: self.n_p_min,
            n_p_max: self.n_p_max,
            phi_s: self.phi_s,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// v0(a/r_p) (paper Eq. 14, or A4 with --model 2).
    V0 {
        #[command(flatten)]
        m: ModelArgs,
        /// Contact radius over pebble radius, in (0, 1].
        #[arg(long = "a-over-rp", allow_negative_numbers = true)]
        a_over_rp: f64,
    },
    /// The inverse: a/r_p, phi_e and N_con (r_p/r0)^-2 at a collision velocity.
    Contact {
        #[command(flatten)]
        m: ModelArgs,
        /// Collision velocity (cm/s), > 0.
        #[arg(long = "v0-cm-s", allow_negative_numbers = true)]
        v0_cm_s: f64,
    },
    /// The low-velocity power law a/r_p ~ v0^(1/2) (corrected Appendix D; --paper: as printed).
    PowerLaw {
        #[command(flatten)]
        m: ModelArgs,
        /// Collision velocity (cm/s), > 0.
        #[arg(long = "v0-cm-s", allow_negative_numbers = true)]
        v0_cm_s: f64,
        /// Use the paper's printed Eq. D4 instead (model 1 only).
        #[arg(long)]
        paper: bool,
    },
    /// A table of the model over log-spaced v0 (CSV on stdout; --json: array of objects).
    Curve {
        #[command(flatten)]
        m: ModelArgs,
        /// Smallest v0 (cm/s).
        #[arg(long = "v0-min", allow_negative_numbers = true)]
        v0_min: f64,
        /// Largest v0 (cm/s).
        #[arg(long = "v0-max", allow_negative_numbers = true)]
        v0_max: f64,
        /// Number of points, 2 to 100000 (contact_model::MAX_CURVE_POINTS).
        #[arg(long, default_value_t = 50)]
        points: usize,
    },
    /// Fit C, C_con or C_2 to simulation data (paper Appendix C, Eqs. C1-C2).
    Fit {
        /// Data file (CSV with header or JSON array; schema in docs/contact-model.md).
        #[arg(long)]
        data: PathBuf,
        /// Which constant: c, c-con or c2.
        #[arg(long, default_value = "c", value_parser = ["c", "c-con", "c2"])]
        what: String,
        /// Bracket low end (default 0.1 for C, 1e-3 for C_con, 0.5 for C_2).
        #[arg(long = "c-min", allow_negative_numbers = true)]
        c_min: Option<f64>,
        /// Bracket high end (default 20 for C, 1e3 for C_con, 100 for C_2).
        #[arg(long = "c-max", allow_negative_numbers = true)]
        c_max: Option<f64>,
        /// Grid points of the sigma^2 curve, 3 to 100000 (contact_model::MAX_CURVE_POINTS).
        #[arg(long, default_value_t = 200)]
        points: usize,
        /// C of model 1 used for phi_e in the C_con fit.
        #[arg(long = "c", default_value_t = 1.5, allow_negative_numbers = true)]
        c: f64,
        /// Also write the sigma^2 curve as SVG here.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Bootstrap replicates for a 95% interval, 2 to 10000 (contact_model::MAX_BOOTSTRAP);
        /// whole pebbles are resampled where the data have a `realization` column.
        #[arg(long)]
        bootstrap: Option<usize>,
        /// Seed of the bootstrap's resampling.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        select: SelectArgs,
    },
    /// Monte Carlo error of a_c,2d (paper Appendix B); --table: the paper's Table 2.
    McError {
        /// Points per trial (ignored with --table).
        #[arg(long = "n-par", default_value_t = 100)]
        n_par: usize,
        /// Trials.
        #[arg(long, default_value_t = 100)]
        trials: usize,
        /// Seed of the Pcg64 streams.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Reproduce Table 2 (N_par = 3 ... 10000) with the fitted law sigma = k/sqrt(N).
        #[arg(long)]
        table: bool,
    },
    /// Write the SVG figures (Figs. 4, 6, 9, 10 right; with --data also the sigma^2 curves, Figs. 7, 8, 10 left).
    Figures {
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Simulation data: adds Fig. 8 (sigma^2(C)) and the data points on Fig. 4.
        #[arg(long)]
        data: Option<PathBuf>,
        /// C of model 1.
        #[arg(long, default_value_t = 1.5, allow_negative_numbers = true)]
        c: f64,
        #[command(flatten)]
        select: SelectArgs,
    },
    /// Write a synthetic data file generated by the model (demo / test input for `fit`).
    Synth {
        /// Output CSV.
        #[arg(long)]
        out: PathBuf,
        /// Material spec.
        #[arg(long, default_value = "ice")]
        material: String,
        /// C used to generate a/r_p.
        #[arg(long, default_value_t = 1.5, allow_negative_numbers = true)]
        c: f64,
        /// C_con used to generate n_con.
        #[arg(long = "c-con", default_value_t = 0.72, allow_negative_numbers = true)]
        c_con: f64,
        /// Log-normal scatter of v0 and n_con (dex).
        #[arg(
            long = "noise-dex",
            default_value_t = 0.05,
            allow_negative_numbers = true
        )]
        noise_dex: f64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Benchmark: microseconds per inverse and seconds per 1000-point sigma^2 scan over 300 points.
    Bench,
}

fn print_json(v: &serde_json::Value) {
    jkr_contact::outln!(
        "{}",
        serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string())
    );
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: &Cli) -> Result<(), ModelError> {
    let json = cli.json;
    match &cli.cmd {
        Cmd::V0 { m, a_over_rp } => {
            let v0 = m.build()?.v0_cm_s(*a_over_rp)?;
            if json {
                print_json(&json!({ "v0_cm_s": v0 }));
            } else {
                jkr_contact::outln!("v0_cm_s = {v0}");
            }
        }
        Cmd::Contact { m, v0_cm_s } => {
            let model = m.build()?;
            let s = model.contact(*v0_cm_s)?;
            if json {
                print_json(&json!({
                    "a_over_rp": s.a_over_rp,
                    "phi_e": s.phi_e,
                    "n_con_norm": s.n_con_norm,
                    "saturated": s.saturated,
                }));
            } else {
                jkr_contact::outln!(
                    "a_over_rp = {}\nphi_e = {}\nn_con_norm = {}\nsaturated = {}",
                    s.a_over_rp,
                    s.phi_e,
                    s.n_con_norm,
                    s.saturated
                );
                if s.saturated {
                    let sat = model.saturation();
                    jkr_contact::outln!(
                        "(v0 exceeds the reachable maximum {} cm/s: {})",
                        sat.v0_max_cm_s,
                        sat.kind
                    );
                }
            }
        }
        Cmd::PowerLaw { m, v0_cm_s, paper } => {
            let model = m.build()?;
            let x = if *paper {
                if model.model() != Model::One {
                    return Err(ModelError::OutOfRange {
                        name: "model",
                        value: 2.0,
                        allowed: "1 with --paper (the paper's Eq. D4 is for model 1)".into(),
                    });
                }
                model.paper_power_law_a_over_rp(*v0_cm_s)?
            } else {
                model.power_law_a_over_rp(*v0_cm_s)?
            };
            if json {
                print_json(&json!({ "a_over_rp": x }));
            } else {
                jkr_contact::outln!("a_over_rp = {x}");
            }
        }
        Cmd::Curve {
            m,
            v0_min,
            v0_max,
            points,
        } => curve(m, *v0_min, *v0_max, *points, json)?,
        Cmd::Fit {
            data,
            what,
            c_min,
            c_max,
            points,
            c,
            plot: plot_path,
            bootstrap,
            seed,
            select,
        } => {
            let target = match what.as_str() {
                "c-con" => FitTarget::CCon,
                "c2" => FitTarget::C2,
                _ => FitTarget::C,
            };
            let mut opts = FitOptions::default_for(target);
            opts.c_min = c_min.unwrap_or(opts.c_min);
            opts.c_max = c_max.unwrap_or(opts.c_max);
            opts.curve_points = *points;
            opts.c_for_phi_e = *c;
            if let Some(b) = bootstrap {
                contact_model::bootstrap::check_replicates(*b)?;
            }
            let rows = read_rows(data)?;
            let extras = read_row_extras(data)?;
            let sel = select_points(data, &rows, &extras, &select.selection())?;
            for note in sel.notes.iter().take(10) {
                eprintln!("skipped {note}");
            }
            if sel.notes.len() > 10 {
                eprintln!("skipped {} more rows", sel.notes.len() - 10);
            }
            let run = |pts: &[FitPoint]| match target {
                FitTarget::C => fit_c(pts, &opts),
                FitTarget::CCon => fit_c_con(pts, &opts),
                FitTarget::C2 => fit_c2(pts, &opts),
            };
            let mut res = run(&sel.points).map_err(|e| with_row_skips(e, &sel.skipped))?;
            res.add_skipped(&sel.skipped);
            let boot = match bootstrap {
                Some(b) => Some(contact_model::bootstrap(
                    &sel.points,
                    Some(&sel.pebbles),
                    *b,
                    *seed,
                    run,
                )?),
                None => None,
            };
            if let Some(p) = plot_path {
                plot::plot_sigma2_curve(&res, p)?;
            }
            if json {
                let mut v =
                    serde_json::to_value(&res).map_err(|e| out_err(Path::new("stdout"), e))?;
                if let (Some(b), Some(o)) = (&boot, v.as_object_mut()) {
                    o.insert("ci95_low".into(), b.ci95_low.into());
                    o.insert("ci95_high".into(), b.ci95_high.into());
                    o.insert("bootstrap_median".into(), b.median.into());
                    o.insert(
                        "bootstrap".into(),
                        serde_json::to_value(b).map_err(|e| out_err(Path::new("stdout"), e))?,
                    );
                }
                print_json(&v);
            } else {
                jkr_contact::outln!(
                    "{} = {}  (sigma2_min = {}, {} points, {} skipped, {} Brent iterations)",
                    target.name(),
                    res.best,
                    res.sigma2_min,
                    res.n_used,
                    res.n_skipped,
                    res.iterations
                );
                if res.n_skipped > 0 {
                    jkr_contact::outln!("skipped: {}", contact_model::skip::describe(&res.skipped));
                }
                if let Some(b) = &boot {
                    jkr_contact::outln!(
                        "95% interval [{}, {}], median {} ({} replicates resampling {} {}, {} failed)",
                        b.ci95_low,
                        b.ci95_high,
                        b.median,
                        b.replicates,
                        b.n_units,
                        match b.resample {
                            contact_model::Resample::Pebbles => "pebbles",
                            contact_model::Resample::Points => "points",
                        },
                        b.n_failed
                    );
                }
                if let Some(cf) = res.closed_form_best {
                    jkr_contact::outln!("closed-form {} = {cf}", target.name());
                }
                if let Some(cf) = res.c_min_feasible {
                    jkr_contact::outln!(
                        "sigma^2 is infinite for {} <= {cf} (phi_e reaches phi_max)",
                        target.name()
                    );
                }
            }
        }
        Cmd::McError {
            n_par,
            trials,
            seed,
            table,
        } => {
            if *table {
                let t = mc_table(&PAPER_N_PAR, *trials, *seed)?;
                if json {
                    print_json(
                        &serde_json::to_value(&t).map_err(|e| out_err(Path::new("stdout"), e))?,
                    );
                } else {
                    jkr_contact::out!("{}", t.to_text());
                }
            } else {
                let s = mc_error(*n_par, *trials, *seed)?;
                let k = s.std * (s.n_par as f64).sqrt();
                if json {
                    print_json(
                        &json!({ "n_par": s.n_par, "trials": s.trials, "mean": s.mean, "std": s.std, "std_sqrt_n": k }),
                    );
                } else {
                    jkr_contact::outln!("mean = {}\nstd = {}\nstd*sqrt(N) = {k}", s.mean, s.std);
                }
            }
        }
        Cmd::Figures {
            out,
            data,
            c,
            select,
        } => figures(out, data.as_deref(), *c, select, json)?,
        Cmd::Synth {
            out,
            material,
            c,
            c_con,
            noise_dex,
            seed,
        } => {
            let spec = SyntheticSpec {
                material: material.clone(),
                phi_s: vec![0.1, 0.2, 0.3, 0.4],
                v0_cm_s: vec![6.0, 20.0, 60.0, 200.0, 600.0, 2000.0],
                c: *c,
                c_con: *c_con,
                noise_dex: *noise_dex,
                seed: *seed,
                r_p_over_r0: 44.0,
            };
            let rows = synthetic_rows(&spec)?;
            write_rows_csv(out, &rows)?;
            if json {
                print_json(&json!({ "rows": rows.len(), "path": out.display().to_string() }));
            } else {
                jkr_contact::outln!("wrote {} rows to {}", rows.len(), out.display());
            }
        }
        Cmd::Bench => bench(json)?,
    }
    Ok(())
}

/// A too-few-points error that also counts the rows skipped while reading the data file.
fn with_row_skips(e: ModelError, rows: &contact_model::SkipCounts) -> ModelError {
    match e {
        ModelError::TooFewPoints {
            what,
            got,
            needed,
            mut skipped,
        } => {
            contact_model::skip::merge_counts(&mut skipped, rows);
            ModelError::TooFewPoints {
                what,
                got,
                needed,
                skipped,
            }
        }
        e => e,
    }
}

fn out_err(p: &Path, e: impl std::fmt::Display) -> ModelError {
    ModelError::Output {
        path: p.display().to_string(),
        detail: e.to_string(),
    }
}

fn curve(
    m: &ModelArgs,
    v0_min: f64,
    v0_max: f64,
    points: usize,
    json: bool,
) -> Result<(), ModelError> {
    let model = m.build()?;
    if !(v0_min.is_finite() && v0_min > 0.0) {
        return Err(ModelError::OutOfRange {
            name: "v0_min",
            value: v0_min,
            allowed: "finite and > 0".into(),
        });
    }
    if !(v0_max.is_finite() && v0_max > v0_min) {
        return Err(ModelError::OutOfRange {
            name: "v0_max",
            value: v0_max,
            allowed: format!("finite and > v0_min = {v0_min}"),
        });
    }
    if !(2..=contact_model::MAX_CURVE_POINTS).contains(&points) {
        return Err(ModelError::OutOfRange {
            name: "points",
            value: points as f64,
            allowed: format!("in [2, {}]", contact_model::MAX_CURVE_POINTS),
        });
    }
    let mut rows = Vec::with_capacity(points);
    for v in log_grid(v0_min, v0_max, points) {
        let s = model.contact(v)?;
        rows.push((v, s, model.power_law_a_over_rp(v)?));
    }
    if json {
        let arr: Vec<_> = rows
            .iter()
            .map(|(v, s, p)| json!({ "v0_cm_s": v, "a_over_rp": s.a_over_rp, "phi_e": s.phi_e, "n_con_norm": s.n_con_norm, "saturated": s.saturated, "power_law_a_over_rp": p }))
            .collect();
        print_json(&serde_json::Value::Array(arr));
    } else {
        jkr_contact::outln!("v0_cm_s,a_over_rp,phi_e,n_con_norm,saturated,power_law_a_over_rp");
        for (v, s, p) in rows {
            jkr_contact::outln!(
                "{v},{},{},{},{},{p}",
                s.a_over_rp,
                s.phi_e,
                s.n_con_norm,
                s.saturated
            );
        }
    }
    Ok(())
}

fn figures(
    out: &Path,
    data: Option<&Path>,
    c: f64,
    select: &SelectArgs,
    json: bool,
) -> Result<(), ModelError> {
    std::fs::create_dir_all(out).map_err(|e| out_err(out, e))?;
    let phis = [0.1, 0.2, 0.3, 0.4];
    let pts: Vec<FitPoint> = match data {
        Some(d) => fit_points(d, &read_rows(d)?, &select.selection())?,
        None => Vec::new(),
    };
    let mut written = Vec::new();
    for mat in [Material::ice(), Material::silicate()] {
        let p = out.join(format!("fig4_{}.svg", mat.name));
        plot::plot_model_curves(&mat, &phis, Model::One, c, &pts, &p)?;
        written.push(p);
        let p = out.join(format!("fig6_n_con_{}.svg", mat.name));
        plot::plot_n_con(&mat, &phis, c, C_CON_DEFAULT, &pts, &p)?;
        written.push(p);
        // Model 2 at C_2 = 7.1 (paper Fig. 10 right); phi_s = 0.1-0.4 are all below its limit.
        let p = out.join(format!("fig10_model2_{}.svg", mat.name));
        plot::plot_model_curves(&mat, &phis, Model::Two, C2_DEFAULT, &pts, &p)?;
        written.push(p);
        let p = out.join(format!("fig9_power_law_{}.svg", mat.name));
        plot::plot_power_law(&mat, &phis, c, &p)?;
        written.push(p);
    }
    if data.is_some() {
        // Fig. 8 (C), Fig. 7 (C_con), Fig. 10 left (C_2): the sigma^2 curves of the three fits.
        let mut o = FitOptions::default_for(FitTarget::CCon);
        o.c_for_phi_e = c;
        let fits = [
            (
                "fig8_sigma2_c.svg",
                fit_c(&pts, &FitOptions::default_for(FitTarget::C))?,
            ),
            ("fig7_sigma2_c_con.svg", fit_c_con(&pts, &o)?),
            (
                "fig10_sigma2_c2.svg",
                fit_c2(&pts, &FitOptions::default_for(FitTarget::C2))?,
            ),
        ];
        for (name, res) in fits {
            let p = out.join(name);
            plot::plot_sigma2_curve(&res, &p)?;
            written.push(p);
        }
    }
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    if json {
        print_json(&json!({ "written": names }));
    } else {
        for n in names {
            jkr_contact::outln!("wrote {n}");
        }
    }
    Ok(())
}

fn bench(json: bool) -> Result<(), ModelError> {
    // Inverse: 10^5 log-spaced v0 over the full range 1e-8 .. 1e5 cm/s, ice and silicate
    // at phi_s = 0.1 (saturates above ~2.8e3 cm/s) and 0.3 (close packing), best of 3 repeats.
    let n = 100_000;
    let v0s = log_grid(1e-8, 1e5, n);
    let mut best_us = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..3 {
        let mut total = 0.0;
        for mat in [Material::ice(), Material::silicate()] {
            for phi in [0.1, 0.3] {
                let m = ContactModel::new(&mat, phi)?;
                let t = Instant::now();
                for &v in &v0s {
                    sink += m.contact(v)?.a_over_rp;
                }
                total += t.elapsed().as_secs_f64();
            }
        }
        best_us = best_us.min(total / (4 * n) as f64 * 1e6);
    }
    // Scan: 300 synthetic points (ice and silicate, phi_s 0.1-0.4), sigma^2 at 1000 C values.
    let mut pts = Vec::new();
    for (mat, seed) in [("ice", 1u64), ("silicate", 2)] {
        let spec = SyntheticSpec {
            material: mat.into(),
            phi_s: vec![0.1, 0.2, 0.3, 0.4],
            v0_cm_s: log_grid(6.0, 600.0, 38),
            c: 1.5,
            c_con: 0.72,
            noise_dex: 0.05,
            seed,
            r_p_over_r0: 44.0,
        };
        let rows = synthetic_rows(&spec)?;
        pts.extend(fit_points(
            Path::new("synthetic"),
            &rows,
            &Selection::default(),
        )?);
    }
    pts.truncate(300);
    let t = Instant::now();
    let curve = Sigma2Curve::new(&pts, Model::One)?;
    // Every C feasible, so each of the 1000 values evaluates all 300 points (no early exit).
    let scan = curve.scan(curve.c_min_feasible() * 1.001, 20.0, 1000);
    let scan_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fit = fit_c(
        &pts,
        &FitOptions {
            curve_points: 1000,
            ..FitOptions::default_for(FitTarget::C)
        },
    )?;
    let fit_s = t.elapsed().as_secs_f64();
    std::hint::black_box(sink);
    if json {
        print_json(&json!({
            "inverse_us": best_us,
            "scan_1000_c_values_s": scan_s,
            "scan_data_points": pts.len(),
            "scan_c_values": scan.len(),
            "fit_c_with_1000_point_curve_s": fit_s,
            "fit_c_best": fit.best,
        }));
    } else {
        jkr_contact::outln!("inverse: {best_us:.3} us per a/r_p(v0)");
        jkr_contact::outln!(
            "sigma^2 scan: {scan_s:.4} s for {} C values over {} data points",
            scan.len(),
            pts.len()
        );
        jkr_contact::outln!(
            "fit_c (1000-point curve + BrentOpt): {fit_s:.4} s, best C = {}",
            fit.best
        );
    }
    Ok(())
}
