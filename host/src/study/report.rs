//! `DIR/report.md`: the sweep, the tables, the charts (referenced relatively,
//! `charts/NAME.png`), the findings and the definitions. No absolute path is written:
//! paths in case errors and in the scene name are cut to their file name.

use super::analysis::{fmt_num, fmt_sig, lowest_velocity_amplification, Run, Slope, SLOPE_POINTS};
use super::charts::Figure;
use super::load::{Kind, Status};
use super::resolution::{self, verdict};
use super::stability::Class;
use super::steadiness::DRIFT_Z;
use super::{Findings, Notes};
use std::fmt::Write as _;

/// `text` with every absolute path cut to its last component (`/a/b/scene.toml:` →
/// `scene.toml:`).
#[must_use]
pub fn strip_dirs(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for token in text.split_inclusive(char::is_whitespace) {
        let lead = token.len() - token.trim_start_matches(['"', '\'', '(', '`', '[']).len();
        let (head, rest) = token.split_at(lead);
        if rest.starts_with('/') && rest.trim_end().len() > 1 {
            out.push_str(head);
            out.push_str(rest.rsplit('/').next().unwrap_or(rest));
        } else {
            out.push_str(token);
        }
    }
    out
}

/// A scene name or path for the report: an absolute path becomes its file name.
#[must_use]
pub fn display_path(p: &str) -> String {
    if std::path::Path::new(p).is_absolute() {
        std::path::Path::new(p)
            .file_name()
            .map_or_else(|| p.to_owned(), |n| n.to_string_lossy().into_owned())
    } else {
        p.to_owned()
    }
}

fn opt(x: Option<f64>, scale: f64) -> String {
    x.map_or_else(|| "–".to_owned(), |v| fmt_num(v * scale))
}

fn pct(x: Option<f64>) -> String {
    x.map_or_else(
        || "–".to_owned(),
        |v| format!("{} %", fmt_sig(100.0 * v, 3)),
    )
}

/// Markdown table cell text: no pipes, one line.
fn cell(s: &str) -> String {
    strip_dirs(s).replace('|', "/").replace('\n', " ")
}

/// The figures not yet placed whose stem starts with `prefix`.
struct Placer<'a> {
    figures: &'a [Figure],
    used: Vec<bool>,
}

impl Placer<'_> {
    fn place(&mut self, s: &mut String, prefix: &str) {
        for (k, f) in self.figures.iter().enumerate() {
            if !self.used[k] && f.stem.starts_with(prefix) {
                self.used[k] = true;
                let _ = write!(
                    s,
                    "![{}](charts/{}.png)\n\n*{}* {} ([SVG](charts/{}.svg))\n\n",
                    f.title, f.stem, f.title, f.caption, f.stem
                );
            }
        }
    }
}

/// The report's text.
#[must_use]
pub fn markdown(f: &Findings, figures: &[Figure], notes: &Notes) -> String {
    let mut s = String::new();
    let sw = &f.study.sweep;
    let mut place = Placer {
        figures,
        used: vec![false; figures.len()],
    };
    let _ = writeln!(s, "# Study report: {}\n", cell(&sw.name));
    let count = |st: Status| f.runs.iter().filter(|r| r.status == st).count();
    let _ = writeln!(
        s,
        "Sweep `{}` of scene `{}`, kind **{}**: {} cases — {} ok, {} stopped, {} refused{}. Written by \
         `sionne report`; the charts are in `charts/` (PNG and SVG), the definitions at the end.\n",
        cell(&sw.name),
        cell(&display_path(&sw.scene)),
        sw.kind.name(),
        f.runs.len(),
        count(Status::Ok),
        count(Status::Stopped),
        count(Status::Refused),
        match count(Status::Failed) {
            0 => String::new(),
            n => format!(", {n} failed (a signal or an output; a resumed sweep reruns them)"),
        }
    );
    let not_run = f.study.not_run();
    if !not_run.is_empty() {
        let _ = writeln!(
            s,
            "**Incomplete: {} of {} cases have a result; not run yet: {}.** Every table, chart and \
             finding below is from the finished cases only.\n",
            f.study.planned.len() - not_run.len(),
            f.study.planned.len(),
            not_run.iter().map(|id| cell(id)).collect::<Vec<_>>().join(", ")
        );
    }
    cases(&mut s, f);
    if !notes.0.is_empty() {
        s.push_str("## Notes: what was left out or assumed\n\n");
        for n in &notes.0 {
            let _ = writeln!(s, "- {}", strip_dirs(n));
        }
        s.push('\n');
    }
    per_run(&mut s, f);
    replicas(&mut s, f);
    per_height(&mut s, f);
    steadiness(&mut s, f);
    match sw.kind {
        Kind::Reference => reference(&mut s, f, &mut place),
        Kind::Accuracy => accuracy(&mut s, f, &mut place),
        Kind::Stability => stability(&mut s, f, &mut place),
    }
    if place.used.iter().any(|u| !u) {
        s.push_str("## Other charts\n\n");
        place.place(&mut s, "");
    }
    definitions(&mut s, f);
    s
}

fn cases(s: &mut String, f: &Findings) {
    s.push_str("## Cases\n\n| case | varied | build | status | error |\n|---|---|---|---|---|\n");
    for r in &f.runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            cell(&r.id),
            cell(&r.label),
            cell(&r.facts.build),
            r.status.name(),
            cell(r.error.as_deref().unwrap_or(""))
        );
    }
    for id in f.study.not_run() {
        let _ = writeln!(s, "| {} |  |  | not run |  |", cell(id));
    }
    s.push('\n');
}

fn per_run(s: &mut String, f: &Findings) {
    s.push_str(
        "## Per run\n\nBeside the project's own numbers, the reference study's (marked *study*; Definitions): \
         Fr = v/√(g·h/2), p at mid-depth (the cells interpolated at h/2), the peak of the slab-mean force profile \
         over the median; v is the depth-averaged imposed velocity (plug: U; shear: half the surface velocity).\n\n\
         | case | varied | profile | v (m/s, depth-averaged) | surface u (m/s) | σ_coh (kPa) | Fr (project: v/√(g h)) \
         | Fr (study: v/√(g h/2)) | Bo (σzz at mid-depth) | bulk density (kg/m³) | σzz (kPa) | p̄ over cells (kPa) | SE(p̄) \
         (kPa) | p at mid-depth (kPa, cells interpolated) | SE (kPa) | median force (N) | peak force (N) | peak/median \
         (project: largest force) | peak/median (study: slab-mean profile) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in f.runs.iter().filter(|r| r.status == Status::Ok) {
        let st = r.study;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&r.id),
            cell(&r.label),
            r.facts.profile.map_or("–", |p| p.name()),
            opt(r.facts.velocity_mps, 1.0),
            opt(
                r.facts
                    .profile
                    .zip(r.facts.velocity_mps)
                    .map(|(p, v)| p.surface_velocity(v)),
                1.0
            ),
            opt(r.facts.sigma_coh_pa, 1e-3),
            opt(r.froude, 1.0),
            opt(st.map(|x| x.froude), 1.0),
            opt(r.bond_number, 1.0),
            opt(r.bulk_density_kg_m3, 1.0),
            opt(r.sigma_zz_pa, 1e-3),
            opt(r.pressure_pa, 1e-3),
            opt(r.pressure_se_pa, 1e-3),
            opt(st.and_then(|x| x.pressure_mid_pa), 1e-3),
            opt(st.and_then(|x| x.pressure_mid_se_pa), 1e-3),
            opt(r.force_median_n, 1.0),
            opt(r.force_peak_n, 1.0),
            opt(r.peak_over_median(), 1.0),
            opt(st.and_then(|x| x.peak_to_median), 1.0)
        );
    }
    s.push('\n');
}

fn replicas(s: &mut String, f: &Findings) {
    if !super::replicas::any(&f.groups) {
        return;
    }
    s.push_str(
        "## Replicas\n\nCases that differ only in their packing seed, grouped (Definitions): the mean over a group's \
         usable runs, the run-to-run SE (std over the runs / √N) next to the within-run SE of that mean \
         (√(Σ SE_i²)/N, each run's own SE), and their ratio — near 1 when a run's own SE holds the run-to-run noise, \
         above 1 when another packing is another load, or when the within-run SE is too small (Definitions, \
         *Within-run SE*: batch means alone, in summaries without `se_rule`, are). The decomposition, the slopes and the charts over velocity \
         use the group means, each with the run-to-run SE from 3 runs on (else the within-run SE).\n\n\
         | group (first case) | varied | runs (usable) | quantity | mean (kPa) | run-to-run SE (kPa) | within-run SE \
         (kPa) | ratio |\n|---|---|---|---|---|---|---|---|\n",
    );
    for g in f.groups.iter().filter(|g| g.ids.len() > 1) {
        for (name, q) in [
            ("p̄ over cells", g.pressure),
            ("p at mid-depth (study, cells interpolated)", g.pressure_mid),
            ("face load (whole upstream face)", g.face),
        ] {
            let Some(q) = q else { continue };
            let _ = writeln!(
                s,
                "| {} | {} | {} ({}) | {name} | {} | {} | {} | {} |",
                cell(&g.ids[0]),
                cell(&g.run.label),
                g.ids.len(),
                g.usable,
                fmt_num(q.mean * 1e-3),
                opt(q.run_to_run_se, 1e-3),
                opt(q.within_se, 1e-3),
                opt(q.ratio(), 1.0)
            );
        }
    }
    s.push('\n');
}

fn per_height(s: &mut String, f: &Findings) {
    s.push_str(
        "## Pressure per cell height\n\nFluctuation = std/mean of the cell's samples; SE = the standard error of \
         the mean with n_eff effective samples (Definitions). Velocities: u(z) imposed by the drive, the \
         approach flow's (beside the pylon, upstream; n/a in runs from before it was measured) and the probe's \
         (just in front of the leading edge).\n\n\
         | case | z (m) | p mean (kPa) | p std (kPa) | fluctuation | SE (kPa) | n_eff | u(z) (m/s) | approach u (m/s) | probe u (m/s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in f.runs.iter().filter(|r| r.status == Status::Ok) {
        for h in &r.heights {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&r.id),
                fmt_num(h.height_m),
                fmt_num(h.pressure_mean_pa * 1e-3),
                fmt_num(h.pressure_std_pa * 1e-3),
                fmt_num(h.fluctuation),
                fmt_num(h.standard_error_pa * 1e-3),
                fmt_num(h.n_eff),
                fmt_num(h.imposed_velocity_mps),
                fmt_num(h.approach_velocity_mps),
                fmt_num(h.velocity_mean_mps)
            );
        }
    }
    s.push('\n');
}

fn steadiness(s: &mut String, f: &Findings) {
    s.push_str("## Steadiness over the window\n\n");
    let usable = f.runs.iter().filter(|r| r.usable()).count();
    let with: Vec<_> = f
        .runs
        .iter()
        .zip(&f.steadiness)
        .filter_map(|(r, st)| st.map(|st| (r, st)))
        .collect();
    if with.is_empty() {
        let _ = writeln!(
            s,
            "No run reports its cell pressures over the window's halves (summaries from before they were \
             recorded): whether the {usable} usable run(s) read a steady load is not known from here.\n"
        );
        return;
    }
    let drifting: Vec<_> = with.iter().filter(|(_, st)| st.drifts()).collect();
    let _ = writeln!(
        s,
        "p̄ over the first and the second half of the window in time, each with its SE (Definitions). \
         **{} of {} run(s) drift** (|z| > {}){}{}. Halves that agree within their errors show that no drift \
         is resolved, not that the load is steady: the test sees a change of about {} × √(SE₁² + SE₂²) or \
         more.\n",
        drifting.len(),
        with.len(),
        fmt_num(DRIFT_Z),
        if drifting.is_empty() {
            String::new()
        } else {
            format!(
                ": {}",
                drifting
                    .iter()
                    .map(|(r, _)| cell(&r.id))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        if with.len() < usable {
            format!(
                "; {} usable run(s) have no halves (summaries from before they were recorded)",
                usable - with.len()
            )
        } else {
            String::new()
        },
        fmt_num(DRIFT_Z)
    );
    s.push_str(
        "| case | varied | p̄ first half (kPa) | SE (kPa) | p̄ second half (kPa) | SE (kPa) | change | z | |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (r, st) in &with {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&r.id),
            cell(&r.label),
            fmt_num(st.pressure_pa[0] * 1e-3),
            fmt_num(st.standard_error_pa[0] * 1e-3),
            fmt_num(st.pressure_pa[1] * 1e-3),
            fmt_num(st.standard_error_pa[1] * 1e-3),
            pct(Some(st.change())),
            fmt_num(st.z()),
            if st.drifts() {
                "drifts"
            } else {
                "within errors"
            }
        );
    }
    s.push('\n');
}

fn reference(s: &mut String, f: &Findings, place: &mut Placer) {
    let density = match f.opts.density_kg_m3 {
        Some(d) => format!("ρ = {} kg/m³ (given with --density)", fmt_num(d)),
        None => {
            "ρ = the measured bulk density of the cohesionless run at the same velocity".to_owned()
        }
    };
    let _ = write!(
        s,
        "## Pressure decomposition\n\nDepth-averaged over the cell heights both runs have; inertial = ρ·u(z)²/2 \
         with {density} and u(z) the imposed velocity at the cell height (plug: v; shear: 2v·z/h); frictional = \
         p̄(σ_coh = 0) − inertial; cohesive = p̄(σ_coh) − p̄(σ_coh = 0). Pressures in kPa. *Inertial (approach)* \
         is ρ·u_a²/2 with u_a the approach velocity the cohesionless run measured beside the pylon at the cell \
         height (n/a when not measured): the drive does not deliver all of u(z) to the pylon, so this is the \
         inertial part the flow actually brings.\n\n\
         | profile | v (m/s) | σ_coh (kPa) | case | p̄ | p̄(σ=0) | inertial | inertial (approach) | frictional | cohesive \
         | p̄/p̄(σ=0) | SE | against 1 | Bo | Fr (project) | Bo/Fr (project) | Bo/Fr (study: Fr = v/√(g h/2)) | ρ (kg/m³) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for d in &f.decomposition {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            d.profile.name(),
            fmt_num(d.velocity_mps),
            fmt_num(d.sigma_coh_pa * 1e-3),
            cell(&d.id),
            fmt_num(d.pressure_pa * 1e-3),
            fmt_num(d.cohesionless_pa * 1e-3),
            fmt_num(d.inertial_pa * 1e-3),
            fmt_num(d.inertial_approach_pa * 1e-3),
            fmt_num(d.frictional_pa * 1e-3),
            fmt_num(d.cohesive_pa * 1e-3),
            fmt_num(d.amplification),
            opt(d.amplification_se, 1.0),
            d.verdict().map_or_else(|| "–".to_owned(), |v| v.text()),
            opt(d.bond_number, 1.0),
            opt(d.froude, 1.0),
            opt(d.bo_over_fr(), 1.0),
            opt(d.study_bo_over_fr(), 1.0),
            fmt_num(d.density_kg_m3)
        );
    }
    if f.decomposition.is_empty() {
        s.push_str(
            "\nNo run has a cohesionless partner at its velocity: no decomposition (see Notes).\n",
        );
    }
    negative_parts(s, f);
    s.push_str(
        "\n### Per height\n\n| case | z (m) | u(z) (m/s) | approach u (m/s) | p (kPa) | inertial (kPa) | inertial, approach \
         (kPa) | frictional (kPa) | cohesive (kPa) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for d in &f.decomposition {
        for h in &d.heights {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&d.id),
                fmt_num(h.height_m),
                fmt_num(h.u_mps),
                fmt_num(h.approach_u_mps),
                fmt_num(h.pressure_pa * 1e-3),
                fmt_num(h.inertial_pa * 1e-3),
                fmt_num(h.inertial_approach_pa * 1e-3),
                fmt_num(h.frictional_pa * 1e-3),
                fmt_num(h.cohesive_pa * 1e-3)
            );
        }
    }
    s.push('\n');
    place.place(s, "pressure_velocity");
    place.place(s, "pressure_bond");

    s.push_str("## Cohesive amplification\n\n");
    let low = lowest_velocity_amplification(&f.decomposition);
    if low.is_empty() {
        s.push_str("No cohesive run has a decomposition.\n\n");
    } else {
        s.push_str(
            "At the lowest velocity of each cohesion (p̄ over cells; *against 1*: resolved when the ratio's SE is \
             below its distance from 1, no amplification):\n\n\
             | profile | σ_coh (kPa) | v (m/s) | p̄/p̄(σ=0) | SE | against 1 | Bo/Fr (study: Fr = v/√(g h/2)) |\n\
             |---|---|---|---|---|---|---|\n",
        );
        for d in low {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                d.profile.name(),
                fmt_num(d.sigma_coh_pa * 1e-3),
                fmt_num(d.velocity_mps),
                fmt_num(d.amplification),
                opt(d.amplification_se, 1.0),
                d.verdict().map_or_else(|| "–".to_owned(), |v| v.text()),
                opt(d.study_bo_over_fr(), 1.0)
            );
        }
        s.push('\n');
    }
    place.place(s, "amplification");

    slopes(s, f);
    face_load(s, f);
    mid_depth(s, f);

    place.place(s, "loglog_pressure_velocity");
    standoff(s, f, place);
    densities(s, f);
    s.push_str("## Fluctuations\n\n");
    let ranges: Vec<String> = f
        .runs
        .iter()
        .filter(|r| r.usable())
        .filter_map(|r| {
            let v: Vec<f64> = r
                .heights
                .iter()
                .map(|h| h.fluctuation)
                .filter(|x| x.is_finite())
                .collect();
            min_max(&v).map(|(lo, hi)| {
                format!(
                    "{} ({}): {}–{}",
                    cell(&r.id),
                    cell(&r.label),
                    fmt_num(lo),
                    fmt_num(hi)
                )
            })
        })
        .collect();
    if ranges.is_empty() {
        s.push_str("No run reports pressure standard deviations.\n\n");
    } else {
        s.push_str("Range over the cell heights of the pressure std/mean, per run (per height in the table above): ");
        s.push_str(&ranges.join("; "));
        s.push_str(".\n\n");
    }
    place.place(s, "pressure_profiles");
    resolution_tally(s, f);
}

fn slopes(s: &mut String, f: &Findings) {
    let fewer = f
        .slopes
        .iter()
        .filter(|sl| sl.velocities_mps.len() < SLOPE_POINTS)
        .count();
    let _ = write!(
        s,
        "## Slope of log p̄ against log v\n\nLeast-squares slope over the {SLOPE_POINTS} highest velocities of each \
         profile and cohesion that have a usable run with a positive p̄ — over fewer where fewer velocities ran \
         (the column *points* says how many; {fewer} of {} slope(s) here rest on fewer than {SLOPE_POINTS}). 2 \
         would be purely inertial, ρu²/2: the last column is the verdict against 2 (*resolved at k SE* when \
         the SE is below |slope − 2|, k = |slope − 2|/SE).\n\n",
        f.slopes.len()
    );
    if f.slopes.is_empty() {
        s.push_str("Fewer than two velocities with a positive p̄ at every cohesion: no slope.\n\n");
        return;
    }
    s.push_str(
        "| profile | σ_coh (kPa) | velocities (m/s) | points | slope | SE | against 2 (inertial) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    slope_rows(s, &f.slopes);
}

/// The rows of a slope table, each with its verdict against 2, and the blank line after.
fn slope_rows(s: &mut String, slopes: &[Slope]) {
    for sl in slopes {
        let us: Vec<String> = sl.velocities_mps.iter().map(|u| fmt_num(*u)).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            sl.profile.name(),
            fmt_num(sl.sigma_coh_pa * 1e-3),
            us.join(", "),
            sl.velocities_mps.len(),
            fmt_num(sl.slope),
            opt(sl.standard_error, 1.0),
            sl.verdict().text()
        );
    }
    s.push('\n');
}

/// The face load beside the cells: per run (group), and the headline numbers on it — the
/// amplification against 1 and the slope against 2, each said resolved or not.
fn face_load(s: &mut String, f: &Findings) {
    let with: Vec<&Run> = f
        .merged
        .iter()
        .filter(|r| r.usable() && r.face.is_some())
        .collect();
    if with.is_empty() {
        s.push_str(
            "## Face load\n\nNo run reports the load on the pylon's whole upstream face (summaries from before \
             it was measured): the headline numbers above rest on the cells only.\n\n",
        );
        return;
    }
    s.push_str(
        "## Face load (the low-noise load)\n\nThe streamwise force on the pylon's whole upstream face per unit \
         projected area, window mean with its within-run SE (Definitions, *Standard error*), beside the cells' p̄ and p at mid-depth (replicas: \
         their mean, SE as in Replicas).\n\n\
         | case | varied | face load (kPa) | SE (kPa) | p̄ over cells (kPa) | SE (kPa) | p at mid-depth (kPa, cells \
         interpolated) | SE (kPa) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &with {
        let face = r.face.expect("filtered");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&r.id),
            cell(&r.label),
            fmt_num(face.pressure_mean_pa * 1e-3),
            opt(face.pressure_se_pa, 1e-3),
            opt(r.pressure_pa, 1e-3),
            opt(r.pressure_within_se_pa.or(r.pressure_se_pa), 1e-3),
            opt(r.study.and_then(|x| x.pressure_mid_pa), 1e-3),
            opt(r.study.and_then(|x| x.pressure_mid_se_pa), 1e-3)
        );
    }
    s.push('\n');
    ratio_table(
        s,
        "Cohesive amplification on the face load, p_face(σ_coh)/p_face(0), at every velocity",
        &f.comparisons.face_ratios,
    );
    if !f.comparisons.face_slopes.is_empty() {
        s.push_str(
            "Slope of log p_face against log v (the same fit as above, on the face load):\n\n\
             | profile | σ_coh (kPa) | velocities (m/s) | points | slope | SE | against 2 (inertial) |\n\
             |---|---|---|---|---|---|---|\n",
        );
        slope_rows(s, &f.comparisons.face_slopes);
    }
}

/// A table of cohesive ratios with their verdicts against 1, under `title` (nothing
/// without ratios).
fn ratio_table(s: &mut String, title: &str, ratios: &[resolution::Ratio]) {
    if ratios.is_empty() {
        return;
    }
    let _ = write!(
        s,
        "{title}:\n\n| profile | v (m/s) | σ_coh (kPa) | ratio | SE | against 1 |\n|---|---|---|---|---|---|\n"
    );
    for r in ratios {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            r.profile.name(),
            fmt_num(r.velocity_mps),
            fmt_num(r.sigma_coh_pa * 1e-3),
            fmt_num(r.ratio),
            opt(r.se, 1.0),
            r.verdict().text()
        );
    }
    s.push('\n');
}

/// p at mid-depth (the study's headline pressure): against the inertial line and its
/// cohesive ratio, each with its verdict.
fn mid_depth(s: &mut String, f: &Findings) {
    let inertial = &f.comparisons.against_inertial;
    if inertial.is_empty() {
        return;
    }
    s.push_str(
        "## Pressure at mid-depth (the study's)\n\np at mid-depth (the cells interpolated at h/2; replicas: the \
         group mean with the run-to-run SE from 3 runs on) against the inertial pressure ρv²/2 of its profile \
         (ρ as on the log–log chart; taken as exact), and its cohesive ratio p_mid(σ_coh)/p_mid(0). It rests \
         on two cells, so its SE is the cells' (Replicas).\n\n\
         | case | profile | v (m/s) | σ_coh (kPa) | p at mid-depth (kPa) | SE (kPa) | ρv²/2 (kPa) | against ρv²/2 |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for a in inertial {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&a.id),
            a.profile.name(),
            fmt_num(a.velocity_mps),
            fmt_num(a.sigma_coh_pa * 1e-3),
            fmt_num(a.pressure_pa * 1e-3),
            opt(a.se_pa, 1e-3),
            fmt_num(a.inertial_pa * 1e-3),
            a.verdict().text()
        );
    }
    s.push('\n');
    ratio_table(
        s,
        "Cohesive ratio at mid-depth, p_mid(σ_coh)/p_mid(0), at every velocity",
        &f.comparisons.mid_ratios,
    );
}

/// The standoff of each replica group: the mean over its runs at each threshold with the
/// run-to-run SE and the SE with the slab quantization.
fn standoff_groups(s: &mut String, f: &Findings) {
    if !super::replicas::any(&f.groups) {
        return;
    }
    let t = &f.opts.thresholds;
    let heads: Vec<String> = t
        .iter()
        .map(|x| format!("at {} × median: mean (m) ± SE", fmt_num(*x)))
        .collect();
    let _ = writeln!(
        s,
        "Over the replicas (Definitions, *Standoff over replicas*): the mean over each group's runs, ± the SE a \
         comparison uses, √(SE_run² + w²/12) (the run-to-run SE and the slab width w's quantization); the \
         run-to-run SE alone in brackets.\n\n| group (first case) | varied | runs | {} |\n|---|---|---|{}",
        heads.join(" | "),
        "---|".repeat(t.len())
    );
    for (g, st) in f.groups.iter().zip(&f.group_standoffs) {
        if g.ids.len() < 2 || st.is_empty() {
            continue;
        }
        let v: Vec<String> = st
            .iter()
            .map(|x| {
                format!(
                    "{}{} ± {} ({})",
                    if x.lower_bound { "≥ " } else { "" },
                    fmt_num(x.mean_m),
                    opt(x.se_m(), 1.0),
                    opt(x.run_to_run_se_m, 1.0)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            cell(&g.ids[0]),
            cell(&g.run.label),
            st[0].runs,
            v.join(" | ")
        );
    }
    s.push('\n');
}

/// The standoff's changes across cohesion and velocity, each with its verdict.
fn standoff_changes(s: &mut String, f: &Findings) {
    if f.standoff_changes.is_empty() {
        return;
    }
    let _ = write!(
        s,
        "What the standoff at {} × median resolves: each group's change from the cohesionless group at its \
         velocity and from the group at the next lower velocity at its cohesion, against √(SE₁² + SE₂²) (one run \
         a case has no run-to-run SE, and then no SE).\n\n\
         | profile | v (m/s) | σ_coh (kPa) | from | standoff (m) | from (m) | change (m) | SE (m) | verdict |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        fmt_num(f.opts.thresholds[0])
    );
    for c in &f.standoff_changes {
        let from = match c.from {
            super::standoff::From::Cohesionless => "σ_coh = 0".to_owned(),
            super::standoff::From::LowerVelocity(v) => format!("v = {} m/s", fmt_num(v)),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {}{} |",
            c.profile().name(),
            fmt_num(c.velocity_mps()),
            fmt_num(c.sigma_coh_pa() * 1e-3),
            from,
            fmt_num(c.standoff_m),
            fmt_num(c.from_m),
            fmt_num(c.delta_m()),
            opt(c.se_m, 1.0),
            c.verdict().text(),
            if c.lower_bound {
                " (a lower bound in it)"
            } else {
                ""
            }
        );
    }
    s.push('\n');
}

/// The tally of every headline comparison: how many are resolved.
fn resolution_tally(s: &mut String, f: &Findings) {
    s.push_str(
        "## Which effects are resolved\n\nEvery headline number of this report against the effect it is compared \
         with (the tables above; Definitions, *Resolved*): *resolved at k SE* when the SE of the compared difference \
         is below the effect, k = |effect|/SE. With 3 replicas a run-to-run SE has 2 degrees of freedom (a 95 % \
         interval is ±4.3 SE), so a verdict below about 4 SE is a weak one.\n\n\
         | number | compared with | resolved | of | k (resolved ones) |\n|---|---|---|---|---|\n",
    );
    for t in resolution::tallies(f) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            t.number,
            t.against,
            t.resolved,
            t.total,
            t.range.map_or_else(
                || "–".to_owned(),
                |(lo, hi)| {
                    let (lo, hi) = (fmt_sig(lo, 2), fmt_sig(hi, 2));
                    if lo == hi {
                        lo
                    } else {
                        format!("{lo}–{hi}")
                    }
                }
            )
        );
    }
    s.push('\n');
}

/// What the negative parts of the decomposition mean, counted and checked against their
/// standard errors.
fn negative_parts(s: &mut String, f: &Findings) {
    let d = &f.decomposition;
    let frictional: Vec<_> = d
        .iter()
        .filter(|x| x.id == x.cohesionless_id && x.frictional_pa < 0.0)
        .collect();
    let cohesive: Vec<_> = d
        .iter()
        .filter(|x| x.id != x.cohesionless_id && x.cohesive_pa < 0.0)
        .collect();
    if frictional.is_empty() && cohesive.is_empty() {
        return;
    }
    let beyond = |v: f64, se: Option<f64>| se.is_some_and(|se| se < v.abs());
    let _ = write!(
        s,
        "\n**Negative parts.** The parts are differences of measured loads and a computed one, so they can be \
         negative. A negative *frictional* part ({} of {} velocity(ies); {} beyond its SE, the SE of p̄(σ=0)) means \
         the cells read less than ρ·u(z)²/2 with the *imposed* u(z): the flow reaches the pylon slower than the \
         drive imposes (compare *inertial (approach)*, with the approach flow's velocity) and with the bulk density \
         of the control spheres, so the computed inertial part overstates what the cells can read; it is not a \
         negative friction. A negative *cohesive* part ({} of {} cohesive run(s); {} beyond its SE, \
         √(SE(p̄)² + SE(p̄₀)²)) is, where it is within its SE, noise between two runs; beyond it, the cohesive run \
         loads the cells less than the cohesionless one at that velocity (a cohesive plug arriving slower, or \
         bonds carrying load past the cells).\n",
        frictional.len(),
        d.iter().filter(|x| x.id == x.cohesionless_id).count(),
        frictional
            .iter()
            .filter(|x| beyond(x.frictional_pa, x.cohesionless_se_pa))
            .count(),
        cohesive.len(),
        d.iter().filter(|x| x.id != x.cohesionless_id).count(),
        cohesive
            .iter()
            .filter(|x| beyond(x.cohesive_pa, x.cohesive_se_pa()))
            .count(),
    );
}

fn standoff(s: &mut String, f: &Findings, place: &mut Placer) {
    let t = &f.opts.thresholds;
    s.push_str("## Mobilized domain and standoff distance\n\n");
    let rows: Vec<(&Run, &Vec<super::standoff::Standoff>)> = f
        .runs
        .iter()
        .zip(&f.standoffs)
        .filter(|(_, x)| !x.is_empty())
        .collect();
    if rows.is_empty() {
        s.push_str(
            "No usable run has both a force profile and a median contact force (see Notes).\n\n",
        );
    } else {
        let heads: Vec<String> = t
            .iter()
            .map(|x| format!("standoff at {} × median (m)", fmt_num(*x)))
            .collect();
        let _ = writeln!(
            s,
            "| case | varied | Fr (study: v/√(g h/2)) | median force (N) | {} |\n|---|---|---|---|{}",
            heads.join(" | "),
            "---|".repeat(t.len())
        );
        for (r, st) in rows {
            let v: Vec<String> = st
                .iter()
                .map(|x| {
                    if x.whole_profile {
                        format!("≥ {} (whole profile)", fmt_num(x.distance_m))
                    } else {
                        format!(
                            "{} ({} slab{})",
                            fmt_num(x.distance_m),
                            x.slabs,
                            if x.slabs == 1 { "" } else { "s" }
                        )
                    }
                })
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                cell(&r.id),
                cell(&r.label),
                opt(r.study.map(|x| x.froude), 1.0),
                opt(r.force_median_n, 1.0),
                v.join(" | ")
            );
        }
        s.push('\n');
    }
    standoff_groups(s, f);
    standoff_changes(s, f);
    place.place(s, "standoff_froude");
    place.place(s, "standoff_threshold");
    place.place(s, "force_profile");
    place.place(s, "force_chains");
    place.place(s, "plan_view");
}

fn densities(s: &mut String, f: &Findings) {
    s.push_str("## Bulk density\n\n");
    if f.densities.is_empty() {
        s.push_str("No usable run reports a bulk density.\n\n");
        return;
    }
    s.push_str(
        "| profile | cohesion | runs | min (kg/m³) | max (kg/m³) |\n|---|---|---|---|---|\n",
    );
    for d in &f.densities {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            d.profile.name(),
            if d.cohesive {
                "σ_coh > 0"
            } else {
                "σ_coh = 0"
            },
            d.runs,
            fmt_num(d.min_kg_m3),
            fmt_num(d.max_kg_m3)
        );
    }
    s.push('\n');
}

fn accuracy(s: &mut String, f: &Findings, place: &mut Placer) {
    s.push_str("## Speed against accuracy\n\n");
    let Some(a) = &f.accuracy else {
        s.push_str("No case ran to the end with pressures: nothing to compare.\n\n");
        return;
    };
    let _ = write!(
        s,
        "Reference: case **{}** ({}), wall time {} s. Its own noise (the relative RMS of the standard errors of its \
         cell means) is {}: errors below that are not resolved.\n\n\
         | case | varied | E (Pa) | wall (s) | particles | error (cells) | error (face load) | SE | face error resolved | \
         Δ velocity | Δ bulk density | heights | Pareto front |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        cell(&a.reference),
        a.rule,
        opt(a.reference_wall_s, 1.0),
        pct(a.noise)
    );
    let mut pts: Vec<&super::accuracy::Point> = a.points.iter().collect();
    pts.sort_by(|x, y| x.wall_s.total_cmp(&y.wall_s));
    for p in pts {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&p.id),
            cell(&p.label),
            opt(p.youngs_modulus_pa, 1.0),
            fmt_num(p.wall_s),
            p.particles.map_or("–".to_owned(), |n| n.to_string()),
            pct(Some(p.error)),
            pct(p.face_error),
            pct(p.face_error_se),
            p.face_error
                .map_or_else(|| "–".to_owned(), |e| verdict(e, p.face_error_se)),
            pct(p.velocity_diff),
            pct(p.density_diff),
            p.heights,
            if p.on_front { "yes" } else { "" }
        );
    }
    for (id, why) in &a.excluded {
        let _ = writeln!(
            s,
            "| {} | not compared: {} | | | | | | | | | | | |",
            cell(id),
            cell(why)
        );
    }
    s.push('\n');
    place.place(s, "accuracy");
    let _ = write!(
        s,
        "### Recommendation\n\n{}\n\n",
        strip_dirs(&super::accuracy::recommendation(a))
    );
}

fn stability(s: &mut String, f: &Findings, place: &mut Placer) {
    s.push_str("## Stability\n\n");
    let Some(points) = &f.stability else { return };
    let wrong: Vec<&super::stability::Point> = points
        .iter()
        .filter(|p| p.class == Class::WrongNotCaught)
        .collect();
    if wrong.is_empty() {
        s.push_str("**Wrong but not caught: none.** Every point whose runs ended agrees with the baseline point \
                    at its velocity and cohesion and has plausible numbers.\n\n");
    } else {
        let ids: Vec<String> = wrong.iter().map(|p| cell(&p.id)).collect();
        let _ = write!(
            s,
            "**Wrong but not caught: {} point(s) ran to the end with wrong numbers and no guard stopped them: {}.**\n\n",
            wrong.len(),
            ids.join(", ")
        );
        let bound = sionne_kernel::DEFAULT_DT_SAFETY;
        let beyond = wrong
            .iter()
            .filter(|p| p.dt_ratio.is_some_and(|d| d > bound))
            .count();
        let _ = write!(
            s,
            "Of these, {beyond} lie above the default bound dt ≤ {} dt_crit, which refuses such a run before it \
             steps unless `run.dt_safety` is raised (as this map does, to test the run-time guards); {} lie within \
             it{}.\n\n",
            fmt_num(bound),
            wrong.len() - beyond,
            if beyond == wrong.len() {
                ""
            } else {
                ": those are wrong with the default settings"
            }
        );
    }
    let counts: Vec<String> = [
        Class::Stable,
        Class::StoppedByGuard,
        Class::Refused,
        Class::WrongNotCaught,
    ]
    .iter()
    .map(|c| {
        format!(
            "{} {}",
            points.iter().filter(|p| p.class == *c).count(),
            c.name()
        )
    })
    .collect();
    let runs: usize = points.iter().map(|p| p.runs).sum();
    let _ = write!(
        s,
        "Counts, over {} points ({runs} runs: a point is a case with its replicas, judged by the mean of its \
         runs): {}.\n\n",
        points.len(),
        counts.join(", ")
    );
    s.push_str("Every point that is not stable (runs: the case and its replicas):\n\n| case | U (m/s) | σ_coh (kPa) | dt/dt_crit | runs | class | reason |\n|---|---|---|---|---|---|---|\n");
    for p in points.iter().filter(|p| p.class != Class::Stable) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            cell(&p.id),
            opt(p.velocity_mps, 1.0),
            opt(p.sigma_coh_pa, 1e-3),
            opt(p.dt_ratio, 1.0),
            p.runs,
            p.class.name(),
            cell(&p.reason)
        );
    }
    s.push('\n');
    what_the_velocities_test(s, f);
    place.place(s, "stability");
}

/// What each imposed velocity of a stability map puts on the integrator: the approach
/// flow the runs that ended actually had (mean over the cell heights, over U) and their
/// largest overlap. A small box can jam, so that the imposed U is met only at the start.
fn what_the_velocities_test(s: &mut String, f: &Findings) {
    let cases = || f.runs.iter().filter(|r| !super::stability::is_replica(r));
    let mut velocities: Vec<f64> = cases().filter_map(|r| r.facts.velocity_mps).collect();
    velocities.sort_by(f64::total_cmp);
    velocities.dedup();
    if velocities.is_empty() {
        return;
    }
    s.push_str(
        "What each imposed velocity tests, over the runs that ended (replicas aside): the approach flow (mean over the cell \
         heights of the velocity beside the pylon upstream, over U) and the largest overlap seen.\n\n\
         | U (m/s) | runs | approach u / U | largest overlap (R) |\n|---|---|---|---|\n",
    );
    let range = |xs: &[f64]| -> String {
        match min_max(xs) {
            None => "–".to_owned(),
            Some((lo, hi)) if (hi - lo).abs() < 5e-3 => format!("{lo:.2}"),
            Some((lo, hi)) => format!("{lo:.2}–{hi:.2}"),
        }
    };
    for u in velocities {
        let ended: Vec<&Run> = cases()
            .filter(|r| r.status == Status::Ok && r.facts.velocity_mps == Some(u))
            .collect();
        let approach: Vec<f64> = ended
            .iter()
            .filter_map(|r| {
                let a: Vec<f64> = r
                    .heights
                    .iter()
                    .map(|h| h.approach_velocity_mps)
                    .filter(|a| a.is_finite())
                    .collect();
                (!a.is_empty() && u > 0.0).then(|| a.iter().sum::<f64>() / a.len() as f64 / u)
            })
            .collect();
        let overlap: Vec<f64> = ended.iter().filter_map(|r| r.max_overlap_ratio).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            fmt_num(u),
            ended.len(),
            range(&approach),
            range(&overlap)
        );
    }
    s.push('\n');
}

/// The smallest and largest of `xs` (None when empty).
fn min_max(xs: &[f64]) -> Option<(f64, f64)> {
    let first = *xs.first()?;
    Some(
        xs.iter()
            .fold((first, first), |(lo, hi), &x| (lo.min(x), hi.max(x))),
    )
}

fn definitions(s: &mut String, f: &Findings) {
    s.push_str("## Definitions\n\n");
    let items = [
        "**Cell pressure** p_k (Pa): the window mean of pressure cell k at height z_k (sum of the face-normal \
         contact forces on the cell's footprint over its area, sampled at the scene's rate from `sensors.start` on).",
        "**Depth-averaged pressure** p̄ (Pa): the arithmetic mean of the cell means over the cells with a finite \
         mean; the cells are evenly spaced over the flow depth, so this is the depth average sampled at the cell \
         heights.",
        "**Fluctuation**: std/mean of a cell's pressure samples over the window.",
        "**Standard error** of a cell mean (Pa): SE_k = std_k/√n_eff with n_eff = clamp(T/τ, 1, n): n samples, \
         window T = n/rate (s), correlation time τ = 2·r̄/|u_k| (s) — the time a grain of mean radius r̄ takes to \
         pass its own diameter at u_k, the mean probe velocity at the cell height (the flow slows in front of the \
         pylon), or the imposed velocity there when the probe reports none. SE(p̄) = √(Σ SE_k²)/K.",
        "**The study's definitions** (*study* in the tables and on the axes; the reference study compares runs by \
         values at mid-flow depth): v the depth-averaged imposed velocity (plug: U; linear shear: U/2, U the surface \
         velocity); Fr = v/√(g·h/2); p at mid-depth = the cells' window means interpolated linearly at h/2 (the \
         nearest cell outside the cells' range), SE from the two cells' SE, √(w₁²SE₁² + w₂²SE₂²); the probe velocity \
         at mid-depth likewise; Bo = σ_coh/σzz at mid-depth; peak/median = the peak of the streamwise profile of \
         the slab-mean normal force over the window-mean median force. Taken from the summary's `reference` object \
         where it has one, else computed by the report from the summary's cells, probes and force profile by these \
         rules.",
        "**Froude number** (project's) Fr = v/√(g·h), v the depth-averaged imposed velocity, h the flow height. \
         **Bond number** Bo = σ_coh/σzz, σzz the vertical stress at mid-depth upstream (Christoffersen average). \
         **Bulk density** (kg/m³): solid fraction × particle density in control spheres of 5 r̄ at mid-depth \
         upstream.",
        "**Median / peak contact force** (N): the median normal contact force magnitude in the control volume in \
         front of the pylon (across its width, over the flow depth), averaged over the window; the largest one seen \
         there. Peak/median is their ratio.",
        "**Decomposition** at velocity v (cells matched by height between a run and the cohesionless run of the \
         same profile and v): inertial_k = ρ·u(z_k)²/2, u(z) the imposed profile (plug: v; shear: 2v·z/h, at the \
         cell height), ρ the measured bulk density of that cohesionless run unless `--density` gives one; \
         frictional_k = p_k(σ_coh = 0) − inertial_k; cohesive_k = p_k(σ_coh) − p_k(σ_coh = 0); each \
         depth-averaged like p̄. **Cohesive amplification** A = p̄(σ_coh)/p̄(σ_coh = 0), against Bo/Fr of the \
         cohesive run; its SE is A·√((SE(p̄)/p̄)² + (SE(p̄₀)/p̄₀)²) over the matched cells, the two runs taken as \
         independent. Replicas (cases that differ only in their seed) are one run with their means; other runs at the same profile, v and σ_coh: the one listed first stands for them.",
        "**Slope**: the least-squares slope of ln p̄ against ln v over the highest velocities of each profile and \
         cohesion; its SE propagates each run's SE(p̄)/p̄ (the error of ln p̄ to first order) through the fit, \
         √(Σ ((x_i − x̄)/Sxx)² (SE_i/p̄_i)²) with x = ln v, Sxx = Σ (x_i − x̄)², the runs taken as independent.",
        "**Mobilized domain** at threshold t: the streamwise slabs of the force profile contiguous from the pylon's \
         leading edge (starting at the slab touching it, walking upstream) whose time-averaged median normal contact \
         force exceeds t × the median contact force; empty when the slab at the edge does not. **Standoff \
         distance** (m): its furthest upstream extent from the leading edge, to the upstream face of its furthest \
         slab (w/2 − x, x the slab centre, w the slab width = the median spacing of the slab centres); 0 when \
         empty; when every slab of the profile is in it, the profile ends first and the standoff is a lower \
         bound (written ≥). The first threshold is the one charted against Fr.",
        "**Standoff over replicas**: a group's standoff at a threshold is the mean over its runs with the \
         run-to-run SE (std/√N); a standoff is a whole number of slabs w, so a comparison uses \
         √(SE_run² + w²/12), w²/12 the variance of a rounding error uniform over one slab (shared by the \
         replicas, which round the same profile shape). A change is resolved when |Δ| > √(SE₁² + SE₂²).",
        "**Resolved**: a headline number is compared with an effect (a cohesive ratio with 1, a slope with 2, p at \
         mid-depth with ρv²/2, a standoff with another group's); *resolved at k SE* when the SE of the compared \
         difference is below |effect|, k = |effect|/SE; *not resolved (SE ≥ |effect|)* otherwise; *not resolved (no \
         SE)* when it has none.",
        "**Accuracy**: reference = the usable case labelled \"reference\", else the one with the smallest \
         dt/dt_crit, then the most precise build (f64, f32, f32-approx), the most particles, the first listed. \
         Error = √(Σ_k (p_k − p_ref,k)² / Σ_k p_ref,k²) over the heights both have; Δ velocity and Δ bulk density \
         are relative differences of the depth-averaged probe velocity and of the bulk density. Cost = the wall \
         time of the stepping loop (s), with the particles. The Pareto front: the cases that no other case beats \
         on both cost and error. The reference's noise: √(Σ SE_k² / Σ p_ref,k²).",
        "**Stability classes**, per *point*: a case with its *replicas* (cases labelled \"replica\" at the same \
         cohesion and dt/dt_crit, the imposed velocity within 1 % of the case's, every other setting and the build \
         the same), judged by the mean of its runs \
         that ended. *Refused* — a run was refused before stepping; *stable* — every run ended with plausible \
         numbers and |p̄ − p̄_b| ≤ max(25 % of |p̄_b|, 3·√(v + v_b)), v the variance of a side's mean (s²/n over its \
         n runs with replicas, else its SE²), and the largest overlap seen within max(10 %, 3·√(r²/n + r_b²/n_b)) \
         of δ_b, r the relative spread of a side's runs (a side of one run borrows the other's), b the smallest-dt \
         point at the same velocity and cohesion whose runs all ended plausibly (stable itself); *stopped by \
         guard* — a run-time guard stopped a run and the runs that ended agree; *wrong but not caught* — runs \
         that ended outside either agreement, or with implausible numbers (a non-finite or missing cell \
         pressure, bulk density above the particle density, largest overlap beyond 1 radius).",
    ];
    for i in items {
        let _ = writeln!(s, "- {i}");
    }
    let with_se: Vec<&Run> = f
        .runs
        .iter()
        .filter(|r| r.usable() && r.pressure_within_se_pa.is_some())
        .collect();
    let batch_only = with_se.iter().filter(|r| r.se_rule.is_none()).count();
    let here = if with_se.is_empty() {
        String::new()
    } else {
        format!(
            " Here {batch_only} of {} runs with one have the batch-means SE alone.",
            with_se.len()
        )
    };
    let _ = writeln!(
        s,
        "- **Within-run SE** (the summary's `pressure_se_pa` of each cell and of the face load; the Replicas' \
         within-run SE, the face load's SE): in summaries that give `se_rule`, the larger of the batch-means SE over \
         16 batches and std·√(2τ/n), τ the integrated autocorrelation time (Sokal's window); before it, the \
         batch-means SE alone, which on the mini runs (212 samples, batches of 13 ms, a cell's τ 5–28 ms) is \
         1.1–2.3× too small for the cells and takes a drift over the window for noise (too large, then, for a \
         walls-mode face load that falls or rises the same way in every packing; \
         docs/where-the-method-fails.md, \"What the within-run SE misses\"). SE(p̄) is that of the series of \
         the cells' mean at each sample (`pressure_depth_average_se_pa`) where the summary has it, else \
         √(Σ SE_k²)/K from the cells' SEs, which leaves out that neighbouring cells load together (1.2–1.3× too \
         small on the mini runs).{here}"
    );
    let _ = writeln!(
        s,
        "- **Steadiness**: the window split midway in time from `sensors.start` to the end of the flow; p̄ and \
         SE(p̄) over each half by the rules above (n_eff from the half's samples); z = (p̄₂ − p̄₁)/√(SE₁² + SE₂²); \
         a run *drifts* when |z| > {}, and then its window mean is not a steady load.",
        fmt_num(DRIFT_Z)
    );
    let _ = writeln!(
        s,
        "- Thresholds used: {}. Scene facts (mean radius, particle density, sampling rate, pylon position) come \
         from the sweep's scene with `[set]` and each case's params; where it cannot be read the reference values \
         are used (0.040 m, 500 kg/m³, 1000 Hz).",
        f.opts
            .thresholds
            .iter()
            .map(|t| fmt_num(*t))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_paths_are_cut_to_their_file_name() {
        assert_eq!(
            strip_dirs("/tmp/x/scene.toml: overlap at 1.2 m/s (\"/a/b/c.csv\")"),
            "scene.toml: overlap at 1.2 m/s (\"c.csv\")"
        );
        assert_eq!(strip_dirs("a / b"), "a / b");
        assert_eq!(display_path("/abs/s.toml"), "s.toml");
        assert_eq!(display_path("mini-plug"), "mini-plug");
    }
}
