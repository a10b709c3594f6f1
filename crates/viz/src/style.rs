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

/// Traffic's colours once the autonomous vessels hold the whole palette.
pub const TRAFFIC_GREYS: [[u8; 3]; 3] = [[96, 96, 96], [140, 140, 140], [60, 60, 60]];

/// The colours of a scene's vessels, in order (`autonomous[i]`: whether vessel `i` is): the
/// autonomous ones take the palette in turn; traffic takes what the autonomous ones left of it
/// (greys when they left none), so that no traffic ever shares an autonomous vessel's colour.
/// A scene whose autonomous vessels come first (every simulated one) is coloured as by
/// [`vessel_colour`].
pub fn fleet_colours(autonomous: &[bool]) -> Vec<[u8; 3]> {
    let n = VESSEL_COLOURS.len();
    let na = autonomous.iter().filter(|a| **a).count();
    let free = n.saturating_sub(na);
    let (mut ia, mut it) = (0, 0);
    autonomous
        .iter()
        .map(|&a| {
            if a {
                ia += 1;
                VESSEL_COLOURS[(ia - 1) % n]
            } else {
                it += 1;
                if free > 0 {
                    VESSEL_COLOURS[na + (it - 1) % free]
                } else {
                    TRAFFIC_GREYS[(it - 1) % TRAFFIC_GREYS.len()]
                }
            }
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traffic_never_shares_an_autonomous_vessels_colour() {
        // Two autonomous vessels among nine recorded boats, one of them listed before them.
        let mut kinds = vec![false];
        kinds.extend([true, true]);
        kinds.extend([false; 8]);
        let c = fleet_colours(&kinds);
        let own: Vec<[u8; 3]> = (0..kinds.len())
            .filter(|&i| kinds[i])
            .map(|i| c[i])
            .collect();
        assert_eq!(own, vec![VESSEL_COLOURS[0], VESSEL_COLOURS[1]]);
        for (i, k) in kinds.iter().enumerate() {
            if !k {
                assert!(!own.contains(&c[i]), "traffic {i}: {:?}", c[i]);
            }
        }
        // Autonomous vessels first (every simulated scene): the colours of before.
        let c = fleet_colours(&[true, true, false, false]);
        assert_eq!(c, (0..4).map(vessel_colour).collect::<Vec<_>>());
        // The palette used up by autonomous vessels: traffic in grey.
        let mut kinds = vec![true; 8];
        kinds.push(false);
        assert_eq!(fleet_colours(&kinds)[8], TRAFFIC_GREYS[0]);
    }
}
