//! The shipped presets, embedded in the binary.

/// Shipped presets: name, description, embedded TOML. Presets are self-contained
/// (generated particles, no packing files), so they work from any folder.
pub(crate) const PRESETS: &[(&str, &str, &str)] = &[
    (
        "bed",
        "settled-bed cross-check: 2.4 x 2.4 x 4.27 m, periodic x/y, floor, hooke law, \
         ~22k generated spheres (r 32-48 mm) falling onto the floor, 2000 steps",
        include_str!("../../scenes/bed.toml"),
    ),
    (
        "bed-small",
        "the bed in a 0.8 x 0.8 x 1.0 m box: 441 spheres, for quick tests",
        include_str!("../../scenes/bed-small.toml"),
    ),
    (
        "vdls-plug",
        "warm wet avalanche at the VdlS pylon: plug flow, h = 4 m, U = 10 m/s, \
         sigma_coh = 15.6 kPa, E = 1e5 Pa, 10 x 7 m, walls mode (~600k particles; long)",
        include_str!("../../scenes/vdls-plug.toml"),
    ),
    (
        "vdls-shear",
        "cold fast avalanche at the VdlS pylon: shear flow, h = 2.5 m, v = 10 m/s \
         depth-averaged (0-20 m/s from bed to surface), sigma_coh = 1.25 kPa, E = 1e5 Pa, \
         10 x 7 m, recirculating (~370k particles; long)",
        include_str!("../../scenes/vdls-shear.toml"),
    ),
    (
        "mini-plug",
        "vdls-plug physics in a 3 x 1.8 m box, h = 1.5 m, U = 4 m/s, E = 1e5 Pa, walls \
         mode (15 204 particles, a minute)",
        include_str!("../../scenes/mini-plug.toml"),
    ),
    (
        "mini-shear",
        "vdls-shear physics in a 3 x 1.8 m box, h = 1.2 m, v = 7.5 m/s depth-averaged \
         (0-15 m/s from bed to surface), E = 1e5 Pa, recirculating (~12k particles, a minute)",
        include_str!("../../scenes/mini-shear.toml"),
    ),
    (
        "walls-small",
        "bed-small between two walls at x = 0 and x = 0.8 m (periodic y only), \
         linear law from E = 1e5 Pa",
        include_str!("../../scenes/walls-small.toml"),
    ),
];

/// Names and one-line descriptions of the shipped presets.
#[must_use]
pub fn presets() -> Vec<(&'static str, &'static str)> {
    PRESETS.iter().map(|&(n, d, _)| (n, d)).collect()
}
