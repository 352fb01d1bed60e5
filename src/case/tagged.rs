//! Deserialisation helpers for the tagged enums ([`FluidBody`], [`Wall`],
//! [`Analysis`]).
//!
//! serde's internally tagged enums buffer the table before dispatching on the
//! tag, which loses TOML spans and key names in type errors. Instead each enum
//! is read through a flat "raw" struct holding every key of every variant (so
//! unknown keys and type errors are reported by toml at the key), and is then
//! converted with `TryFrom`, which rejects keys of another variant and missing
//! keys by name. The conversion runs inside the map visitor, so toml attaches
//! the span of the entry's own table to those errors.

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, Visitor, value::MapAccessDeserializer};

use super::schema::{Analysis, FluidBody, Roughness, Vec3, Wall};

/// Default boundary particle layers of every wall.
pub(super) const DEFAULT_LAYERS: u32 = 2;

/// Default initial temperature of every fluid body \[K\].
pub(super) const DEFAULT_TEMPERATURE: f64 = 300.0;

/// Visitor reading a table as `R`, then converting it to `T`.
struct ViaRaw<R, T>(PhantomData<(R, T)>);

impl<'de, R, T> Visitor<'de> for ViaRaw<R, T>
where
    R: Deserialize<'de>,
    T: TryFrom<R, Error = String>,
{
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        let raw = R::deserialize(MapAccessDeserializer::new(map))?;
        T::try_from(raw).map_err(de::Error::custom)
    }
}

macro_rules! deserialize_via {
    ($t:ty, $raw:ty) => {
        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_map(ViaRaw::<$raw, $t>(PhantomData))
            }
        }
    };
}

deserialize_via!(FluidBody, FluidRaw);
deserialize_via!(Wall, WallRaw);
deserialize_via!(Analysis, AnalysisRaw);

/// The value of a required key, or an error naming it.
fn need<T>(tag: &str, key: &str, v: Option<T>) -> Result<T, String> {
    v.ok_or_else(|| format!("missing field `{key}` (required for {tag})"))
}

/// Rejects keys present in the raw table that `tag` does not accept.
fn only(tag: &str, present: &[(&str, bool)], allowed: &[&str]) -> Result<(), String> {
    match present.iter().find(|(k, p)| *p && !allowed.contains(k)) {
        Some((k, _)) => Err(format!(
            "unknown field `{k}` for {tag}, expected one of `{}`",
            allowed.join("`, `")
        )),
        None => Ok(()),
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum FluidShape {
    Block,
    Sphere,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FluidRaw {
    shape: FluidShape,
    material: Option<String>,
    min: Option<Vec3>,
    max: Option<Vec3>,
    center: Option<Vec3>,
    diameter: Option<f64>,
    stretch: Option<Vec3>,
    surface_inset: Option<f64>,
    velocity: Option<Vec3>,
    temperature: Option<f64>,
    release_time: Option<f64>,
}

impl TryFrom<FluidRaw> for FluidBody {
    type Error = String;

    fn try_from(r: FluidRaw) -> Result<Self, String> {
        let present = [
            ("min", r.min.is_some()),
            ("max", r.max.is_some()),
            ("center", r.center.is_some()),
            ("diameter", r.diameter.is_some()),
            ("stretch", r.stretch.is_some()),
            ("surface_inset", r.surface_inset.is_some()),
        ];
        let velocity = r.velocity.unwrap_or_default();
        let temperature = r.temperature.unwrap_or(DEFAULT_TEMPERATURE);
        let release_time = r.release_time.unwrap_or(0.0);
        Ok(match r.shape {
            FluidShape::Block => {
                let t = "shape = \"block\"";
                only(
                    t,
                    &present,
                    &[
                        "shape",
                        "material",
                        "min",
                        "max",
                        "velocity",
                        "temperature",
                        "release_time",
                    ],
                )?;
                FluidBody::Block {
                    material: need(t, "material", r.material)?,
                    min: need(t, "min", r.min)?,
                    max: need(t, "max", r.max)?,
                    velocity,
                    temperature,
                    release_time,
                }
            }
            FluidShape::Sphere => {
                let t = "shape = \"sphere\"";
                let keys = [
                    "shape",
                    "material",
                    "center",
                    "diameter",
                    "stretch",
                    "surface_inset",
                    "velocity",
                ];
                only(t, &present, &keys)?;
                FluidBody::Sphere {
                    material: need(t, "material", r.material)?,
                    center: need(t, "center", r.center)?,
                    diameter: need(t, "diameter", r.diameter)?,
                    stretch: r.stretch.unwrap_or([1.0; 3]),
                    surface_inset: r.surface_inset.unwrap_or(0.0),
                    velocity,
                    temperature,
                    release_time,
                }
            }
        })
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum WallShape {
    Box,
    Plane,
    HeightField,
    Rough,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WallRaw {
    shape: WallShape,
    layers: Option<u32>,
    no_slip: Option<bool>,
    temperature: Option<f64>,
    min: Option<Vec3>,
    max: Option<Vec3>,
    open_top: Option<bool>,
    point: Option<Vec3>,
    normal: Option<Vec3>,
    size: Option<[f64; 2]>,
    origin: Option<[f64; 2]>,
    spacing: Option<[f64; 2]>,
    heights: Option<Vec<Vec<f64>>>,
    roughness: Option<Roughness>,
}

impl TryFrom<WallRaw> for Wall {
    type Error = String;

    fn try_from(r: WallRaw) -> Result<Self, String> {
        let present = [
            ("min", r.min.is_some()),
            ("max", r.max.is_some()),
            ("open_top", r.open_top.is_some()),
            ("point", r.point.is_some()),
            ("normal", r.normal.is_some()),
            ("size", r.size.is_some()),
            ("origin", r.origin.is_some()),
            ("spacing", r.spacing.is_some()),
            ("heights", r.heights.is_some()),
            ("roughness", r.roughness.is_some()),
        ];
        let layers = r.layers.unwrap_or(DEFAULT_LAYERS);
        let no_slip = r.no_slip.unwrap_or(false);
        let temperature = r.temperature;
        Ok(match r.shape {
            WallShape::Box => {
                let t = "shape = \"box\"";
                only(
                    t,
                    &present,
                    &["shape", "layers", "no_slip", "min", "max", "open_top"],
                )?;
                Wall::Box {
                    min: need(t, "min", r.min)?,
                    max: need(t, "max", r.max)?,
                    open_top: r.open_top.unwrap_or(false),
                    layers,
                    no_slip,
                    temperature,
                }
            }
            WallShape::Plane => {
                let t = "shape = \"plane\"";
                only(
                    t,
                    &present,
                    &["shape", "layers", "no_slip", "point", "normal", "size"],
                )?;
                Wall::Plane {
                    point: need(t, "point", r.point)?,
                    normal: need(t, "normal", r.normal)?,
                    size: need(t, "size", r.size)?,
                    layers,
                    no_slip,
                    temperature,
                }
            }
            WallShape::Rough => {
                let t = "shape = \"rough\"";
                let keys = ["shape", "layers", "no_slip", "point", "size", "roughness"];
                only(t, &present, &keys)?;
                Wall::Rough {
                    point: need(t, "point", r.point)?,
                    size: need(t, "size", r.size)?,
                    roughness: need(t, "roughness", r.roughness)?,
                    layers,
                    no_slip,
                    temperature,
                }
            }
            WallShape::HeightField => {
                let t = "shape = \"height_field\"";
                let keys = ["shape", "layers", "no_slip", "origin", "spacing", "heights"];
                only(t, &present, &keys)?;
                Wall::HeightField {
                    origin: need(t, "origin", r.origin)?,
                    spacing: need(t, "spacing", r.spacing)?,
                    heights: need(t, "heights", r.heights)?,
                    layers,
                    no_slip,
                    temperature,
                }
            }
        })
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum AnalysisKind {
    Hydrostatic,
    DamBreak,
    Poiseuille,
    Sphericity,
    OscillatingDroplet,
    Spread,
    #[serde(rename = "conduction_1d")]
    Conduction1d,
    Stefan,
    ContactTemperature,
    SlidingFilm,
    SheetRetraction,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AnalysisRaw {
    kind: AnalysisKind,
    settle_time: Option<f64>,
    channel: Option<[f64; 2]>,
    diameter: Option<f64>,
    surface_z: Option<f64>,
    interface_z: Option<f64>,
    profile_times: Option<Vec<f64>>,
}

impl TryFrom<AnalysisRaw> for Analysis {
    type Error = String;

    fn try_from(r: AnalysisRaw) -> Result<Self, String> {
        let present = [
            ("settle_time", r.settle_time.is_some()),
            ("channel", r.channel.is_some()),
            ("diameter", r.diameter.is_some()),
            ("surface_z", r.surface_z.is_some()),
            ("interface_z", r.interface_z.is_some()),
            ("profile_times", r.profile_times.is_some()),
        ];
        Ok(match r.kind {
            AnalysisKind::Hydrostatic => {
                let t = "kind = \"hydrostatic\"";
                only(t, &present, &["kind", "settle_time"])?;
                Analysis::Hydrostatic {
                    settle_time: need(t, "settle_time", r.settle_time)?,
                }
            }
            AnalysisKind::DamBreak => {
                only("kind = \"dam_break\"", &present, &["kind"])?;
                Analysis::DamBreak {}
            }
            AnalysisKind::Spread => {
                let t = "kind = \"spread\"";
                only(
                    t,
                    &present,
                    &["kind", "diameter", "surface_z", "profile_times"],
                )?;
                Analysis::Spread {
                    diameter: need(t, "diameter", r.diameter)?,
                    surface_z: need(t, "surface_z", r.surface_z)?,
                    profile_times: r.profile_times.unwrap_or_default(),
                }
            }
            AnalysisKind::Sphericity => {
                only("kind = \"sphericity\"", &present, &["kind"])?;
                Analysis::Sphericity {}
            }
            AnalysisKind::OscillatingDroplet => {
                only("kind = \"oscillating_droplet\"", &present, &["kind"])?;
                Analysis::OscillatingDroplet {}
            }
            AnalysisKind::SheetRetraction => {
                only("kind = \"sheet_retraction\"", &present, &["kind"])?;
                Analysis::SheetRetraction {}
            }
            AnalysisKind::Stefan => {
                let t = "kind = \"stefan\"";
                only(t, &present, &["kind", "surface_z"])?;
                Analysis::Stefan {
                    surface_z: need(t, "surface_z", r.surface_z)?,
                }
            }
            AnalysisKind::SlidingFilm => {
                let t = "kind = \"sliding_film\"";
                only(t, &present, &["kind", "surface_z"])?;
                Analysis::SlidingFilm {
                    surface_z: need(t, "surface_z", r.surface_z)?,
                }
            }
            AnalysisKind::ContactTemperature => {
                let t = "kind = \"contact_temperature\"";
                only(t, &present, &["kind", "interface_z"])?;
                Analysis::ContactTemperature {
                    interface_z: need(t, "interface_z", r.interface_z)?,
                }
            }
            AnalysisKind::Conduction1d => {
                let t = "kind = \"conduction_1d\"";
                only(t, &present, &["kind", "channel"])?;
                Analysis::Conduction1d {
                    channel: need(t, "channel", r.channel)?,
                }
            }
            AnalysisKind::Poiseuille => {
                let t = "kind = \"poiseuille\"";
                only(t, &present, &["kind", "channel"])?;
                Analysis::Poiseuille {
                    channel: need(t, "channel", r.channel)?,
                }
            }
        })
    }
}
