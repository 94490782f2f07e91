//! The evaluation report as Markdown: every number next to its definition.

use crate::metrics::{EvalReport, EvalSplit};

/// Definition of the interpolation error, printed with the numbers.
pub const INTERPOLATION_DEFINITION: &str = "for each evaluation pair (i, j) and α ∈ {¼, ½, ¾}: \
decode z_α = (1−α)z_i + αz_j; mean over point pairs (k ≠ l) of |D_g(dec z_α)_kl − ((1−α)D_g(X_i) + \
αD_g(X_j))_kl|, divided by the mean target distance; averaged over pairs and α. D_g: heat-method \
geodesics (robust, t = h², symmetrized), the same on data and decodings.";

/// Definition of the interpolation error against the decoded endpoints.
pub const DECODED_ENDPOINTS_DEFINITION: &str = "the interpolation error with the target \
(1−α)D_g(dec z_i) + αD_g(dec z_j): the geodesics of the two endpoints' reconstructions instead \
of the data's, as in the interpolation loss (paper Eq. 3, X′ = decodings). It measures how far the \
decoded path is from the metric interpolation of its own ends; the reconstruction error of the \
endpoints does not enter it.";

/// Definition of the interpolation error at the endpoints.
pub const ENDPOINTS_DEFINITION: &str = "the interpolation error at α = 0 and 1: for each shape \
that ends an evaluation pair, the geodesic distortion of its reconstruction dec(enc(X)) against \
D_g(X) (the interpolation error's definition with the reconstruction as the decoding); mean over \
those shapes. An interpolated decoding is measured against the data's geodesics too, so its \
error starts from this value at the two ends of its path.";

/// Definition of the disentanglement error.
pub const DISENTANGLEMENT_DEFINITION: &str = "for shapes i, j of different styles and poses \
whose combination (style of i, pose of j) is a shape k of the data: decode (z_int(i) | z_ext(j)), \
rigidly align it to X_k (rotation, reflection allowed), mean point-to-point distance; in data \
units and in % of X_k's diameter (largest vertex-to-vertex distance). Baseline: the same for i's \
own reconstruction (what a swap that does nothing scores).";

/// Definition of the reconstruction error.
pub const RECONSTRUCTION_DEFINITION: &str = "dec(enc(X)) rigidly aligned to X (reflection \
allowed), mean point-to-point distance, % of X's diameter; mean over the shapes of each split.";

/// Definition of the frame diagnostics.
pub const FRAME_DEFINITION: &str = "the orthogonal matrix R that aligns dec(enc(X)) to X in \
the reconstruction error: its rotation angle (of −R when R reflects), and whether it reflects. \
0° and none mirrored: the decodings come out in the data's frame, upright and not mirrored.";

/// Definition of the per-vertex distortion.
pub const DISTORTION_DEFINITION: &str = "for vertex k of an interpolated decoding: mean over l ≠ k \
of |D_kl − T_kl| divided by the mean target distance (T = the interpolated target); statistics \
over every vertex of every interpolated decoding. Its mean is the interpolation error.";

fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| "–".into(), |v| format!("{:.2} %", 100.0 * v))
}

fn plain_percent(value: Option<f64>) -> String {
    value.map_or_else(|| "–".into(), |v| format!("{v:.2} %"))
}

/// Mean reconstruction error (% of diameter) over the shapes of one split.
pub fn reconstruction_percent(report: &EvalReport, test: bool) -> Option<f64> {
    let values: Vec<f64> = report
        .reconstruction
        .iter()
        .filter(|s| s.test == test)
        .map(|s| s.percent_of_diameter)
        .collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// The report as a Markdown section: a table of the headline numbers, then the definitions.
pub fn to_markdown(report: &EvalReport, title: &str) -> String {
    let mut out = format!("## {title}\n\n");
    let split = match report.interpolation_split {
        EvalSplit::Test => "the test shapes",
        EvalSplit::Train => "the training shapes",
        EvalSplit::All => "all shapes",
    };
    let pairs = {
        let mut names: Vec<(&str, &str)> =
            report.interpolation.iter().map(|s| (s.first.as_str(), s.second.as_str())).collect();
        names.dedup();
        names.len()
    };
    out += "| metric | value |\n|---|---|\n";
    out += &format!(
        "| interpolation error ({pairs} pairs of {split}, {} decodings) | {} |\n",
        report.interpolation.len(),
        percent(report.interpolation_error)
    );
    out += &format!(
        "| … same-style pairs | {} |\n| … different-style pairs | {} |\n",
        percent(report.interpolation_error_isometric),
        percent(report.interpolation_error_non_isometric)
    );
    out += &format!(
        "| … against the decoded endpoints | {} |\n",
        percent(report.interpolation_error_decoded_endpoints)
    );
    out += &format!(
        "| … at the endpoints (α = 0, 1: the reconstructions' geodesic error) | {} |\n",
        percent(report.endpoint_geodesic_error)
    );
    if let Some(d) = report.distortion {
        out += &format!(
            "| per-vertex distortion: median / p90 / p99 / max | {:.2} / {:.2} / {:.2} / {:.2} % |\n",
            100.0 * d.median,
            100.0 * d.p90,
            100.0 * d.p99,
            100.0 * d.max
        );
    }
    out += &format!(
        "| disentanglement error ({} swaps) | {} ({}) |\n",
        report.disentanglement.len(),
        plain_percent(report.disentanglement_percent),
        report.disentanglement_error.map_or_else(|| "–".into(), |v| format!("{v:.4} units"))
    );
    out += &format!(
        "| … baseline: no swap | {} |\n",
        plain_percent(report.disentanglement_baseline_percent)
    );
    out += &format!(
        "| reconstruction error, train / test shapes | {} / {} |\n",
        plain_percent(reconstruction_percent(report, false)),
        plain_percent(reconstruction_percent(report, true))
    );
    if !report.reconstruction.is_empty() {
        let mut angles: Vec<f64> = report.reconstruction.iter().map(|s| s.frame_degrees).collect();
        angles.sort_by(f64::total_cmp);
        let mirrored = report.reconstruction.iter().filter(|s| s.mirrored).count();
        out += &format!(
            "| frame of the reconstructions: median / max rotation to the data, mirrored | {:.1}° / {:.1}°, {mirrored} of {} |\n",
            angles[angles.len() / 2],
            angles[angles.len() - 1],
            angles.len()
        );
    }
    if report.failed_decodings > 0 {
        out += &format!(
            "| decodings skipped (degenerate geodesics) | {} |\n",
            report.failed_decodings
        );
    }
    out += &format!("\n{} vertices per shape.", report.num_vertices);
    if let Some(note) = &report.split_note {
        out += &format!(" Note: {note}.");
    }
    out += "\n\nDefinitions:\n";
    out += &format!("- **Interpolation error**: {INTERPOLATION_DEFINITION}\n");
    out += &format!("- **… against the decoded endpoints**: {DECODED_ENDPOINTS_DEFINITION}\n");
    out += &format!("- **… at the endpoints**: {ENDPOINTS_DEFINITION}\n");
    out += &format!("- **Per-vertex distortion**: {DISTORTION_DEFINITION}\n");
    out += &format!("- **Disentanglement error**: {DISENTANGLEMENT_DEFINITION}\n");
    out += &format!("- **Reconstruction error**: {RECONSTRUCTION_DEFINITION}\n");
    out += &format!("- **Frame**: {FRAME_DEFINITION}\n");
    out
}
