//! The study-level page: charts across several sweep folders, so that plug and shear
//! (each its own sweep) are drawn together as the study draws them.
//! `sionne report OUT --sweeps A,B,…` reads each sweep folder as `sionne report` does
//! (without rewriting their reports) and writes `OUT/report.md` and `OUT/charts/`:
//! - `loglog_pressure_velocity`: p at mid-depth against the depth-averaged velocity,
//!   log–log with ± SE bars and the inertial line of each sweep's profile
//!   ([`super::charts::loglog`]);
//! - `standoff_froude`: the standoff distance at the first threshold against the study's
//!   Fr = v/√(g·h/2), one series per sweep and cohesion.
//!
//! Paths in `OUT/report.md` are the sweep folders relative to `OUT` when they can be
//! (else their names), never absolute.

use super::charts::{self, loglog, Figure, Writer};
use super::error::StudyError;
use super::{analyse, load, Findings, ReportOptions};
use crate::study::analysis::fmt_num;
use crate::study::resolution;
use crate::study::standoff::From;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What [`across`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct AcrossOutcome {
    /// `OUT/report.md`.
    pub report: PathBuf,
    /// The charts written (`charts/NAME.svg` and `.png`).
    pub charts: Vec<String>,
}

/// The study-level page of the sweep folders `dirs` into `out`.
///
/// # Errors
///
/// One line: fewer than one folder, a folder that is not a sweep folder (as
/// `sionne report` says it), the font missing, or a file that cannot be written.
pub fn across(
    dirs: &[PathBuf],
    out: &Path,
    opts: &ReportOptions,
) -> Result<AcrossOutcome, StudyError> {
    super::check(opts)?;
    if dirs.is_empty() {
        return Err(StudyError::NoSweeps);
    }
    let mut all: Vec<(String, Findings)> = Vec::new();
    for d in dirs {
        let f = analyse(load::study(d)?, opts.clone());
        all.push((relative(d, out), f));
    }
    std::fs::create_dir_all(out).map_err(|source| StudyError::File {
        path: out.to_owned(),
        doing: "cannot create",
        source,
    })?;
    let mut w = Writer::new(out)?;
    let mut figures: Vec<Figure> = Vec::new();
    let (mut series, mut inertial) = (Vec::new(), Vec::new());
    for (_, f) in &all {
        let tag = format!("{}: ", f.study.sweep.name);
        let (s, i) = loglog::series_of(&f.merged, opts.density_kg_m3, &tag);
        series.extend(s);
        inertial.extend(i);
    }
    if !series.is_empty() {
        w.write(
            "loglog_pressure_velocity",
            &loglog::LogLog {
                title:
                    "Pressure against velocity, plug and shear (log–log, the study's definitions)"
                        .into(),
                series,
                inertial,
            },
        )?;
        figures.push(Figure {
            stem: "loglog_pressure_velocity".into(),
            title: "Pressure at mid-depth against depth-averaged velocity, every sweep".into(),
            caption: loglog::caption(),
        });
    }
    let standoff: Vec<_> = all
        .iter()
        .flat_map(|(_, f)| {
            charts::reference::standoff_series(f, &format!("{}: ", f.study.sweep.name))
        })
        .collect();
    if !standoff.is_empty() {
        w.write(
            "standoff_froude",
            &charts::reference::standoff_chart(&opts.thresholds, standoff),
        )?;
        figures.push(Figure {
            stem: "standoff_froude".into(),
            title: "Standoff distance against the study's Fr, every sweep".into(),
            caption: format!(
                "The furthest upstream extent of the mobilized domain at {} × the median contact force (the \
                 time-averaged streamwise profile, see each sweep's report) against Fr = v/√(g·h/2), v the \
                 depth-averaged imposed velocity; one series per sweep and cohesion; replicas: their mean, bars \
                 ± the SE with the slab quantization (none for one run).",
                fmt_num(opts.thresholds[0])
            ),
        });
    }
    let text = page(&all, &figures);
    let path = out.join("report.md");
    std::fs::write(&path, text).map_err(|source| StudyError::File {
        path: path.clone(),
        doing: "cannot write",
        source,
    })?;
    Ok(AcrossOutcome {
        report: path,
        charts: w
            .written
            .iter()
            .flat_map(|s| [format!("charts/{s}.svg"), format!("charts/{s}.png")])
            .collect(),
    })
}

/// `dir` relative to `out` when both are relative paths or share a root (`../mini-plug`),
/// else its last component.
fn relative(dir: &Path, out: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).ok();
    let (Some(d), Some(o)) = (
        abs(dir),
        abs(out).or_else(|| {
            let parent = out
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            abs(parent).map(|p| p.join(out.file_name().unwrap_or_default()))
        }),
    ) else {
        return super::report::display_path(&dir.to_string_lossy());
    };
    crate::sweep::case::relative_path(&o, &d)
        .to_string_lossy()
        .into_owned()
}

fn page(all: &[(String, Findings)], figures: &[Figure]) -> String {
    let mut s = String::from("# The study across sweeps\n\n");
    let _ = writeln!(
        s,
        "Written by `sionne report OUT --sweeps …` from {} sweep folder(s); each sweep's own report has its tables, \
         its SEs and its definitions. Here the study's definitions throughout: v the depth-averaged imposed velocity, \
         Fr = v/√(g·h/2), p at mid-depth (the cells interpolated at h/2).\n",
        all.len()
    );
    s.push_str("| sweep | folder | kind | cases | ok |\n|---|---|---|---|---|\n");
    for (dir, f) in all {
        let _ = writeln!(
            s,
            "| {} | [{dir}]({dir}/report.md) | {} | {} | {} |",
            f.study.sweep.name,
            f.study.sweep.kind.name(),
            f.runs.len(),
            f.runs.iter().filter(|r| r.usable()).count()
        );
    }
    s.push('\n');
    for fig in figures {
        let _ = write!(
            s,
            "![{}](charts/{}.png)\n\n*{}* {} ([SVG](charts/{}.svg))\n\n",
            fig.title, fig.stem, fig.title, fig.caption, fig.stem
        );
    }
    s.push_str(
        "Each sweep's replica groups (a case with its replicas; one run a case where a sweep has none): p at \
         mid-depth against the inertial ρv²/2 of its profile (ρ as on the chart), and the standoff at the first \
         threshold (mean ± the SE with the slab quantization) against the group at the next lower velocity of the \
         same sweep and cohesion; verdicts as in the sweeps' reports (*resolved at k SE* when the SE of the compared \
         difference is below it).\n\n\
         | sweep | group (first case) | profile | σ_coh (kPa) | v (m/s, depth-averaged) | Fr (study: v/√(g h/2)) | p at \
         mid-depth (kPa, cells interpolated) | SE (kPa) | against ρv²/2 | standoff (m, first threshold) | against the \
         lower velocity |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let num = |x: Option<f64>, k: f64| x.map_or_else(|| "–".to_owned(), |x| fmt_num(x * k));
    for (_, f) in all {
        let inertial = &f.comparisons.against_inertial;
        for ((g, r), st) in f.groups.iter().zip(&f.merged).zip(&f.group_standoffs) {
            let Some(v) = r.study.filter(|_| r.usable()) else {
                continue;
            };
            let against = inertial
                .iter()
                .find(|a| a.id == r.id)
                .map_or_else(|| "–".to_owned(), |a| a.verdict().text());
            let key = crate::study::analysis::grid_key(r);
            let change = f
                .standoff_changes
                .iter()
                .find(|c| matches!(c.from, From::LowerVelocity(_)) && Some(c.key) == key);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                f.study.sweep.name,
                g.ids[0],
                r.facts.profile.map_or("–", |p| p.name()),
                num(r.facts.sigma_coh_pa, 1e-3),
                fmt_num(v.velocity_mps),
                fmt_num(v.froude),
                num(v.pressure_mid_pa, 1e-3),
                num(v.pressure_mid_se_pa, 1e-3),
                against,
                st.first().map_or_else(
                    || "–".to_owned(),
                    |x| format!(
                        "{}{} ± {}",
                        if x.lower_bound { "≥ " } else { "" },
                        fmt_num(x.mean_m),
                        num(x.se_m(), 1.0)
                    )
                ),
                change.map_or_else(|| "–".to_owned(), |c| c.verdict().text()),
            );
        }
    }
    s.push('\n');
    s.push_str(
        "Which effects each sweep resolves (its report's last table): the headline numbers against the effects they \
         are compared with.\n\n| sweep | number | compared with | resolved | of |\n|---|---|---|---|---|\n",
    );
    for (_, f) in all {
        if f.study.sweep.kind != crate::study::load::Kind::Reference {
            continue;
        }
        for t in resolution::tallies(f) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                f.study.sweep.name, t.number, t.against, t.resolved, t.total
            );
        }
    }
    s.push('\n');
    s
}
