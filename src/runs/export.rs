//! Export: a run directory as one MCAP file that Foxglove opens — the time series, every body's
//! pose, the robot's shapes, the on-board camera (re-rendered from the logged states, bit for bit
//! as the run saw it), its calibration, and the detected and desired features on the image.
//!
//! MCAP rather than rerun: measured on this machine kind, a crate writing MCAP costs 46 crates,
//! 90 s of a clean single-core build and 1.5 MB of binary; rerun's SDK 415 crates, 1116 s and
//! 9.1 MB. Messages are JSON with Foxglove's well-known schema names, so no protobuf compiler.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::Path;

use base64::Engine as _;
use nalgebra::{Isometry3, UnitQuaternion};
use serde_json::{json, Value};

use crate::mujoco::{Data, GeomId, GeomType, Model, ObjectId, ObjectKind, RenderQuality};
use crate::report::atomic::WriteError;
use crate::robot::frames::isometry_from_mujoco;
use crate::runs::replay::{LoggedRun, ReplayError};
use crate::runs::view::{LoggedRenderer, ViewError, Viewpoint};
use crate::vision::pinhole::CameraModel;

/// Topics of the file.
pub mod topic {
    /// Every column of `timeseries.csv`, a message per row.
    pub const TIMESERIES: &str = "/floatsim/timeseries";
    /// Every body's pose in the world (`foxglove.FrameTransforms`).
    pub const TF: &str = "/tf";
    /// The robot's collision shapes, fixed to their bodies (`foxglove.SceneUpdate`).
    pub const SCENE: &str = "/robot/shapes";
    /// The on-board camera (`foxglove.CompressedImage`, PNG).
    pub const IMAGE: &str = "/camera/image";
    /// Its intrinsics (`foxglove.CameraCalibration`).
    pub const CALIBRATION: &str = "/camera/calibration";
    /// Detected (green) and desired (red) features (`foxglove.ImageAnnotations`).
    pub const FEATURES: &str = "/camera/features";
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Reading the run.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// Rendering it.
    #[error(transparent)]
    View(#[from] ViewError),
    /// Writing the file.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// Encoding it.
    #[error("writing MCAP: {0}")]
    Mcap(String),
}

impl From<mcap::McapError> for ExportError {
    fn from(e: mcap::McapError) -> Self {
        ExportError::Mcap(e.to_string())
    }
}

/// What an export wrote.
#[derive(Debug, Clone, Default)]
pub struct ExportCounts {
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

fn stamp(t: f64) -> Value {
    let ns = nanos(t);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// Minimal JSON schemas: Foxglove recognises its types by name; the properties help its panels.
fn schema(name: &str) -> Value {
    let time = json!({"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}});
    match name {
        "foxglove.CompressedImage" => json!({
            "type": "object", "title": name,
            "properties": {"timestamp": time, "frame_id": {"type": "string"},
                "data": {"type": "string", "contentEncoding": "base64"}, "format": {"type": "string"}}
        }),
        _ => json!({"type": "object", "title": name}),
    }
}

fn vec3(v: &nalgebra::Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

/// Foxglove primitives for one geom, in its body's frame (`pose`); none for planes and meshes.
fn primitives(kind: GeomType, size: [f64; 3], pose: &Isometry3<f64>, out: &mut Value) {
    let p =
        json!({"position": vec3(&pose.translation.vector), "orientation": quat(&pose.rotation)});
    let colour = json!({"r": 0.75, "g": 0.75, "b": 0.78, "a": 1.0});
    let push = |key: &str, v: Value, out: &mut Value| {
        out[key].as_array_mut().expect("arrays").push(v);
    };
    match kind {
        GeomType::Sphere => push(
            "spheres",
            json!({"pose": p, "size": {"x": 2.0 * size[0], "y": 2.0 * size[0], "z": 2.0 * size[0]}, "color": colour}),
            out,
        ),
        GeomType::Ellipsoid => push(
            "spheres",
            json!({"pose": p, "size": {"x": 2.0 * size[0], "y": 2.0 * size[1], "z": 2.0 * size[2]}, "color": colour}),
            out,
        ),
        GeomType::Box => push(
            "cubes",
            json!({"pose": p, "size": {"x": 2.0 * size[0], "y": 2.0 * size[1], "z": 2.0 * size[2]}, "color": colour}),
            out,
        ),
        GeomType::Cylinder | GeomType::Capsule => {
            let d = 2.0 * size[0];
            push(
                "cylinders",
                json!({"pose": p, "size": {"x": d, "y": d, "z": 2.0 * size[1]}, "bottom_scale": 1.0, "top_scale": 1.0, "color": colour}),
                out,
            );
            if kind == GeomType::Capsule {
                // The capsule's end caps.
                for s in [-1.0, 1.0] {
                    let end = pose * nalgebra::Point3::new(0.0, 0.0, s * size[1]);
                    push(
                        "spheres",
                        json!({"pose": {"position": vec3(&end.coords), "orientation": quat(&pose.rotation)},
                               "size": {"x": d, "y": d, "z": d}, "color": colour}),
                        out,
                    );
                }
            }
        }
        GeomType::Plane | GeomType::HeightField | GeomType::Mesh => {}
    }
}

/// The robot's geoms as one entity per body, fixed to its frame, from the state in `data`.
fn robot_shapes(model: &Model, data: &Data, robot_root: usize) -> Value {
    let mut entities: BTreeMap<usize, Value> = BTreeMap::new();
    for g in 0..model.ngeom() {
        let Ok(id) = model.checked::<GeomId>(g) else {
            continue;
        };
        let body = model.geom_body(id).index();
        if model.body_root(model.geom_body(id)).index() != robot_root {
            continue;
        }
        let Ok(kind) = model.geom_type(id) else {
            continue;
        };
        let world_body = isometry_from_mujoco(&data.xpos()[3 * body..], &data.xmat()[9 * body..]);
        let world_geom =
            isometry_from_mujoco(&data.geom_xpos()[3 * g..], &data.geom_xmat()[9 * g..]);
        let entity = entities.entry(body).or_insert_with(|| {
            json!({"timestamp": stamp(0.0), "frame_id": model.name_of(ObjectKind::Body, body),
                   "id": model.name_of(ObjectKind::Body, body), "frame_locked": true,
                   "spheres": [], "cubes": [], "cylinders": []})
        });
        primitives(
            kind,
            model.geom_size(id),
            &(world_body.inverse() * world_geom),
            entity,
        );
    }
    json!({"deletions": [], "entities": entities.into_values().collect::<Vec<_>>()})
}

/// Every body of the robot's tree as a transform from the world, at time `t`.
fn transforms(model: &Model, data: &Data, robot_root: usize, t: f64) -> Value {
    let list: Vec<Value> = (1..model.nbody())
        .filter(|&b| model.body_roots()[b] as usize == robot_root)
        .map(|b| {
            let pose = isometry_from_mujoco(&data.xpos()[3 * b..], &data.xmat()[9 * b..]);
            json!({"timestamp": stamp(t), "parent_frame_id": "world",
                   "child_frame_id": model.name_of(ObjectKind::Body, b),
                   "translation": vec3(&pose.translation.vector), "rotation": quat(&pose.rotation)})
        })
        .collect();
    json!({ "transforms": list })
}

/// The row's value as JSON: a number where it parses as one, else the text.
fn field(v: &str) -> Value {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => json!(x),
        Ok(_) => Value::Null,
        Err(_) => json!(v),
    }
}

/// Points of one feature set, if every coordinate of the row is a number.
fn feature_points(row: &BTreeMap<&str, &str>, prefix: &str) -> Option<Vec<Value>> {
    (0..4)
        .map(|k| {
            let u: f64 = row
                .get(format!("{prefix}{k}_u_px").as_str())?
                .parse()
                .ok()?;
            let v: f64 = row
                .get(format!("{prefix}{k}_v_px").as_str())?
                .parse()
                .ok()?;
            (u.is_finite() && v.is_finite()).then(|| json!({"x": u + 0.5, "y": v + 0.5}))
        })
        .collect()
}

/// The channels of the file, with their sequence numbers.
struct Channels {
    ids: BTreeMap<&'static str, (u16, u32)>,
    counts: ExportCounts,
}

impl Channels {
    fn put<W: Write + std::io::Seek>(
        &mut self,
        mcap: &mut mcap::Writer<W>,
        name: &'static str,
        t: f64,
        v: &Value,
    ) -> Result<(), ExportError> {
        let (channel, seq) = self.ids.get_mut(name).expect("registered");
        *seq += 1;
        *self.counts.messages.entry(name.to_string()).or_default() += 1;
        mcap.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: *channel,
                sequence: *seq,
                log_time: nanos(t),
                publish_time: nanos(t),
            },
            v.to_string().as_bytes(),
        )?;
        Ok(())
    }

    /// One camera frame at `t`: the image as PNG, the calibration, and the detected and
    /// desired features of `fields` (the row's columns).
    fn put_camera<W: Write + std::io::Seek>(
        &mut self,
        mcap: &mut mcap::Writer<W>,
        t: f64,
        frame_id: &str,
        pinhole: &CameraModel,
        image: image::RgbImage,
        fields: &BTreeMap<&str, &str>,
    ) -> Result<(), ExportError> {
        let mut png = Vec::new();
        image::DynamicImage::ImageRgb8(image)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| ExportError::Mcap(e.to_string()))?;
        self.put(
            mcap,
            topic::IMAGE,
            t,
            &json!({"timestamp": stamp(t), "frame_id": frame_id, "format": "png",
                "data": base64::engine::general_purpose::STANDARD.encode(&png)}),
        )?;
        let (fx, fy, cx, cy) = (pinhole.fx, pinhole.fy, pinhole.cx, pinhole.cy);
        self.put(
        mcap,
        topic::CALIBRATION,
        t,
        &json!({"timestamp": stamp(t), "frame_id": frame_id, "width": pinhole.width, "height": pinhole.height,
                "distortion_model": "plumb_bob", "D": [0.0, 0.0, 0.0, 0.0, 0.0],
                "K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "P": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]}),
    )?;
        let mut points = Vec::new();
        for (prefix, [r, g, b]) in [("feature", [0.0, 0.8, 0.0]), ("desired", [0.9, 0.0, 0.0])] {
            if let Some(p) = feature_points(fields, prefix) {
                points.push(json!({"timestamp": stamp(t), "type": 1, "points": p,
                "outline_color": {"r": r, "g": g, "b": b, "a": 1.0}, "thickness": 8.0}));
            }
        }
        self.put(
            mcap,
            topic::FEATURES,
            t,
            &json!({"circles": [], "points": points, "texts": []}),
        )?;
        Ok(())
    }
}

/// The MCAP file on `file`: its schemas and channels registered, `run`'s config and summary
/// written as its metadata.
fn start_file<W: Write + std::io::Seek>(
    file: W,
    run: &LoggedRun,
) -> Result<(mcap::Writer<W>, Channels), ExportError> {
    let mut mcap = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .library(concat!("floatsim ", env!("CARGO_PKG_VERSION")))
        .create(file)?;
    let mut channels = Channels {
        ids: BTreeMap::new(),
        counts: ExportCounts::default(),
    };
    for (name, schema_name) in [
        (topic::TIMESERIES, "floatsim.TimeseriesRow"),
        (topic::TF, "foxglove.FrameTransforms"),
        (topic::SCENE, "foxglove.SceneUpdate"),
        (topic::IMAGE, "foxglove.CompressedImage"),
        (topic::CALIBRATION, "foxglove.CameraCalibration"),
        (topic::FEATURES, "foxglove.ImageAnnotations"),
    ] {
        let s = mcap.add_schema(
            schema_name,
            "jsonschema",
            schema(schema_name).to_string().as_bytes(),
        )?;
        let c = mcap.add_channel(s, name, "json", &BTreeMap::new())?;
        channels.ids.insert(name, (c, 0));
    }
    mcap.write_metadata(&mcap::records::Metadata {
        name: "floatsim run".into(),
        metadata: BTreeMap::from([
            ("config.toml".into(), run.scenario.to_toml()),
            (
                "summary.json".into(),
                std::fs::read_to_string(run.dir.join("summary.json")).unwrap_or_default(),
            ),
        ]),
    })?;
    Ok((mcap, channels))
}

/// Writes `run` as the new MCAP file `out`, streamed into a temporary file beside it and moved
/// into place when complete: a failed or interrupted export leaves no file, and an existing
/// file is never replaced.
pub fn export(run: &LoggedRun, out: &Path) -> Result<ExportCounts, ExportError> {
    let io = |source: std::io::Error| {
        ExportError::Write(WriteError {
            path: out.to_path_buf(),
            source,
        })
    };
    if out.exists() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            "exists; floatsim never overwrites a file: choose a new --out",
        )));
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    // Mode 0666 less the umask, as the run's other files.
    let tmp = tempfile::Builder::new()
        .prefix(".export.")
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
        .tempfile_in(parent)
        .map_err(io)?;
    let counts = write_mcap(run, BufWriter::new(tmp.as_file()))?;
    tmp.persist_noclobber(out).map_err(|e| io(e.error))?;
    Ok(counts)
}

fn write_mcap<W: Write + std::io::Seek>(
    run: &LoggedRun,
    file: W,
) -> Result<ExportCounts, ExportError> {
    let quality = if run.scenario.render_quality_high {
        RenderQuality::High
    } else {
        RenderQuality::Fast
    };
    let (w, h) = crate::vision::pinhole::IMAGE_SIZE;
    let mut renderer = LoggedRenderer::new(run, Viewpoint::Camera(None), w, h, quality)?;
    let model = renderer.data().model_arc().clone();
    let names = renderer.names().clone();
    let base = model.body(&names.base).map_err(ViewError::from)?;
    let root = model.body_root(base).index();
    let camera = model.camera(&names.camera).map_err(ViewError::from)?;
    let pinhole = CameraModel::from_fovy(
        model.pinhole_fovy_deg(camera).map_err(ViewError::from)?,
        w,
        h,
    );
    let camera_period = 1.0 / run.scenario.camera_rate;
    let (mut mcap, mut channels) = start_file(file, run)?;
    let frame_id = names.camera.as_str();
    let mut first = true;
    for row in run.rows()? {
        let row = row?;
        let state = row.state()?;
        let t = state.time;
        let fields: BTreeMap<&str, &str> = row.fields().collect();
        let values: serde_json::Map<String, Value> = fields
            .iter()
            .map(|(k, v)| (k.to_string(), field(v)))
            .collect();
        channels.put(&mut mcap, topic::TIMESERIES, t, &Value::Object(values))?;
        // The run rendered a frame where t is a whole number of camera periods.
        let frames = t / camera_period;
        let image = if (frames - frames.round()).abs() < 1e-6 {
            Some(crate::report::image_io::frame_rgb(
                &renderer.render(&state, false)?,
            ))
        } else {
            renderer.restore(&state);
            None
        };
        let data = renderer.data();
        if first {
            channels.put(
                &mut mcap,
                topic::SCENE,
                t,
                &robot_shapes(&model, data, root),
            )?;
            first = false;
        }
        channels.put(&mut mcap, topic::TF, t, &transforms(&model, data, root, t))?;
        let Some(image) = image else { continue };
        channels.put_camera(&mut mcap, t, frame_id, &pinhole, image, &fields)?;
    }
    mcap.finish()?;
    mcap.into_inner()
        .flush()
        .map_err(|e| ExportError::Mcap(e.to_string()))?;
    Ok(channels.counts)
}
