//! Colours shared by every picture (and by later viewers, so that a vessel has the same colour in a
//! PNG, an animation and the HTML replay). Colours are sRGB `[r, g, b]`.

use gracht_world::RegionTag;
use gracht_world::map::PolygonKind;

/// Land and quays: warm light grey-beige.
pub const LAND: [u8; 3] = [228, 221, 207];
/// Open water: clear light blue.
pub const WATER: [u8; 3] = [166, 207, 236];
/// Obstacle cells of a raster (map_server) map.
pub const RASTER_OBSTACLE: [u8; 3] = LAND;
/// Text, axes and outlines.
pub const INK: [u8; 3] = [34, 34, 34];
/// Secondary text (captions, region labels' outlines).
pub const MUTED: [u8; 3] = [90, 90, 90];

/// The Okabe–Ito colour-blind-safe palette, reordered so that the first colours stand out best
/// against [`WATER`]: vermillion, blue, bluish green, reddish purple, orange, black, sky blue,
/// yellow.
pub const VESSEL_COLOURS: [[u8; 3]; 8] = [
    [213, 94, 0],
    [0, 114, 178],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [0, 0, 0],
    [86, 180, 233],
    [240, 228, 66],
];

/// The colour of the `index`-th vessel of a scene (the palette repeats after eight).
pub fn vessel_colour(index: usize) -> [u8; 3] {
    VESSEL_COLOURS[index % VESSEL_COLOURS.len()]
}

/// Fill colour of an obstacle polygon.
pub fn obstacle_colour(kind: PolygonKind) -> [u8; 3] {
    match kind {
        PolygonKind::Pier => [92, 92, 96],
        PolygonKind::Houseboat => [110, 72, 40],
        PolygonKind::Quay => [196, 184, 160],
        PolygonKind::Island => [184, 196, 156],
        PolygonKind::Water | PolygonKind::Other => [128, 128, 128],
    }
}

/// What an obstacle kind is called in a legend.
pub fn obstacle_label(kind: PolygonKind) -> &'static str {
    match kind {
        PolygonKind::Pier => "bridge pier",
        PolygonKind::Houseboat => "houseboat",
        PolygonKind::Quay => "quay",
        PolygonKind::Island => "island",
        PolygonKind::Water | PolygonKind::Other => "obstacle",
    }
}

/// Colour of a start/goal region tag (purple–green diverging ends and a red, distinguishable
/// with the common colour-vision deficiencies).
pub fn region_colour(tag: RegionTag) -> [u8; 3] {
    match tag {
        RegionTag::High => [202, 0, 32],
        RegionTag::Low => [27, 120, 55],
        RegionTag::Dataset => [118, 42, 131],
    }
}

/// The tag a region is coloured by when it has several: the most specific one.
pub fn primary_tag(tags: &[RegionTag]) -> Option<RegionTag> {
    RegionTag::ALL.into_iter().find(|t| tags.contains(t))
}

/// Fill opacity and outline width (design px) of a region by tag: the many, overlapping dataset
/// regions are the faintest (and dashed), the four high regions the strongest.
pub(crate) fn region_look(tag: RegionTag) -> (f64, f64) {
    match tag {
        RegionTag::High => (0.10, 2.2),
        RegionTag::Low => (0.08, 1.7),
        RegionTag::Dataset => (0.05, 1.5),
    }
}

/// A colour blended towards black.
pub(crate) fn darken(c: [u8; 3], t: f64) -> [u8; 3] {
    c.map(|v| (v as f64 * (1.0 - t)).round() as u8)
}
