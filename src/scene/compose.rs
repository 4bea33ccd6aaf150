//! The scene floatsim builds around a user's robot, in MuJoCo's virtual file system (the robot's
//! file is never edited on disk): zero gravity and RK4 at the run's step; the robot's own world
//! geoms, lights, actuators, sensors, options and keyframes kept out; a free joint on the base;
//! position servos on every hinge; the initial posture with the CoM at the cabin's centre; the
//! cabin, with the four-dot pattern facing the camera; and, for `CONT`, welds on the feet.
//!
//! What floatsim cannot model is refused by name: ball and slide joints, a second free joint,
//! equality constraints (they couple joints the controller treats as free), `<include>`.

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};

use crate::mujoco::{Data, JointId, JointType, Model, MujocoError, ObjectId, ObjectKind};
use crate::robot::frames::isometry_from_mujoco;
use crate::robot::parts::RobotNames;
use crate::robot::profile::{CameraSpec, PostureSpec, Profile};
use crate::scene::servo::servos;
pub(crate) use crate::scene::xml::{num, nums};
use crate::scene::xml::{Element, Node};
use crate::vision::pinhole::mujoco_camera_from_optical;

/// The camera floatsim mounts when a profile gives a `[camera]` table.
pub const MOUNTED_CAMERA: &str = "floatsim_camera";
/// The free joint floatsim adds to a base whose name a joint of the robot has.
const FREE_JOINT: &str = "floatsim_free_joint";
/// The scene's main file in the VFS.
const MAIN: &str = "floatsim_scene.xml";
/// The cabin's file in the VFS.
const CABIN: &str = "cabin.xml";

/// Why a scene cannot be built around a robot.
#[derive(Debug, thiserror::Error)]
pub enum ComposeError {
    /// The profile.
    #[error(transparent)]
    Profile(#[from] crate::robot::profile::ProfileError),
    /// Reading the robot's file.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// Its size budget.
    #[error(transparent)]
    Budget(#[from] crate::input::mjcf::BudgetError),
    /// MuJoCo, on the robot alone or on the scene.
    #[error(transparent)]
    Model(#[from] MujocoError),
    /// Something floatsim cannot handle, or a name the profile gives that the model lacks.
    #[error("robot '{file}': {message}")]
    Unsupported {
        /// The robot's file.
        file: String,
        /// What, where (element, line), and what to do.
        message: String,
    },
}

/// A scene built around a profile's robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ComposedScene {
    /// The VFS files: the main one first.
    pub files: Vec<(String, String)>,
    /// The robot's parts in it.
    pub names: RobotNames,
    /// The profile it came from.
    pub profile: std::path::PathBuf,
    /// What floatsim kept out of the physics (the file's own world geoms, lights, actuators…).
    pub notes: Vec<String>,
    /// Whether the feet are welded to the cabin.
    pub feet_held: bool,
    /// The values of its initial keyframe.
    initial: InitialState,
}

/// The initial keyframe's values.
#[derive(Debug, Clone, PartialEq)]
struct InitialState {
    /// The configuration (nq).
    qpos: Vec<f64>,
    /// The servos' references (nu, one per hinge).
    ctrl: Vec<f64>,
}

impl ComposedScene {
    /// Loads it, with its initial keyframe.
    pub fn load(&self) -> Result<Model, MujocoError> {
        let files: Vec<(&str, &str)> = self
            .files
            .iter()
            .map(|(n, t)| (n.as_str(), t.as_str()))
            .collect();
        let mut model = Model::from_memory(MAIN, &files)?;
        let key = model.key(&self.names.initial_key)?;
        model.set_key(key, &self.initial.qpos, &self.initial.ctrl)?;
        Ok(model)
    }
}

struct Composer<'a> {
    profile: &'a Profile,
    file: String,
}

impl Composer<'_> {
    fn fail(&self, message: String) -> ComposeError {
        ComposeError::Unsupported {
            file: self.file.clone(),
            message,
        }
    }
}

/// Builds the scene around `profile`'s robot, with the feet welded if `feet_held`, at the
/// physics step `timestep` [s].
pub fn compose(
    profile: &Profile,
    feet_held: bool,
    timestep: f64,
) -> Result<ComposedScene, ComposeError> {
    let path = profile.model_path();
    let c = Composer {
        profile,
        file: path.display().to_string(),
    };
    let mut notes = Vec::new();
    let mut root = read_robot(&c, &path, &mut notes)?;
    // The posture of a keyframe, by joint name, read from the file as the user wrote it, with
    // its asset paths resolved (its meshes must load to read the keyframe).
    let posture = posture_angles(&c, &root.write())?;
    keep_out_own_elements(&c, &mut root, &mut notes)?;
    float_the_base(&c, &mut root)?;
    let camera = mount_camera(&c, &mut root)?;
    set_physics(&mut root, timestep);

    // Pass 1: the robot alone, to check its joints and find where things are at the posture.
    let alone = Arc::new(load_alone(&c, &path, &root)?);
    let hinges = check_joints(&c, &alone)?;
    let names = RobotNames {
        base: profile.base_body.clone(),
        camera: camera.clone(),
        initial_key: crate::robot::coman::INITIAL_KEY.into(),
        feet: profile.feet.clone(),
        reported_joint: profile.reported_joint.clone(),
    };
    check_names(&c, &alone, &names, &hinges)?;
    let data = initial_state(&c, &alone, posture, &hinges)?;
    let cam = alone.camera(&camera)?;
    let optical = isometry_from_mujoco(
        &data.cam_xpos()[3 * cam.index()..],
        &data.cam_xmat()[9 * cam.index()..],
    ) * mujoco_camera_from_optical();
    let pattern =
        crate::scene::pattern::place(&profile.pattern, &optical, alone.camera_fovy_deg(cam))
            .map_err(|m| c.fail(m))?;
    let cabin = crate::scene::cabin::around(&pattern, &profile.base_body);
    if let Some(clash) = crate::scene::cabin::first_clash(&root, &cabin, !profile.is_urdf()) {
        return Err(c.fail(clash));
    }

    // Pass 2: the scene.
    let mut scene = root;
    scene.children.push(Node::Element(Element::new(
        "include",
        &[("file", CABIN.into())],
    )));
    scene
        .children
        .push(Node::Element(servos(profile, &alone, &hinges)));
    // The keyframe's values are set after compiling (ComposedScene::load): MJCF text caps an
    // attribute's numbers, which a robot with many joints would exceed.
    let mut keyframe = Element::new("keyframe", &[]);
    keyframe.children.push(Node::Element(Element::new(
        "key",
        &[("name", names.initial_key.clone())],
    )));
    scene.children.push(Node::Element(keyframe));
    let initial = initial_state_of(&alone, data.qpos(), &hinges);
    if feet_held {
        scene
            .children
            .push(Node::Element(foot_welds(&c, &alone, &data)?));
    }
    Ok(ComposedScene {
        files: vec![(MAIN.into(), scene.write()), (CABIN.into(), cabin.write())],
        names,
        profile: profile.path.clone(),
        notes,
        feet_held,
        initial,
    })
}

/// The robot's file as a tree, checked to be one MJCF file (a URDF through MuJoCo's import),
/// with its meshes found and its asset directories made absolute.
fn read_robot(
    c: &Composer,
    path: &std::path::Path,
    notes: &mut Vec<String>,
) -> Result<Element, ComposeError> {
    let profile = c.profile;
    let text = if profile.is_urdf() {
        urdf_text(c, path, notes)?
    } else {
        crate::input::mjcf::check(path)?;
        crate::input::read_text(path, "robot MJCF", crate::input::MODEL_BYTES)?
    };
    let mut root = Element::parse(&text).map_err(|e| c.fail(format!("not XML: {e}")))?;
    if root.name != "mujoco" {
        return Err(c.fail(format!(
            "the root element is <{}>: a profile's model is MJCF (<mujoco>) or URDF (.urdf)",
            root.name
        )));
    }
    if let Some(inc) = root.descendants().into_iter().find(|e| e.name == "include") {
        return Err(c.fail(format!(
            "<include> at line {}: a profile's model must be one file (merge the included files into it)",
            inc.line
        )));
    }
    let robot_dir = path
        .parent()
        .unwrap_or(std::path::Path::new("."))
        .to_path_buf();
    if !profile.is_urdf() {
        crate::scene::meshes::prepare_mjcf(&mut root, &robot_dir, &profile.package_dirs(), notes)
            .map_err(|e| c.fail(e.to_string()))?;
    }
    // Assets on disk stay where the file says: relative to the robot's own directory.
    let compiler = root.child_or_insert("compiler");
    for key in ["meshdir", "texturedir"] {
        let dir = match compiler.attr(key).or(compiler.attr("assetdir")) {
            Some(d) if std::path::Path::new(d).is_absolute() => d.to_string(),
            Some(d) => robot_dir.join(d).display().to_string(),
            None => robot_dir.display().to_string(),
        };
        compiler.attributes.retain(|(k, _)| k != key);
        compiler.attributes.push((key.into(), dir));
    }
    compiler.attributes.retain(|(k, _)| k != "assetdir");
    Ok(root)
}

/// The robot alone, as floatsim rewrote it. MuJoCo's messages name lines of the text it reads:
/// when it refuses the rewritten text, the file as the user wrote it is loaded, so that a
/// defect of the file is reported at its own lines.
fn load_alone(c: &Composer, path: &std::path::Path, root: &Element) -> Result<Model, ComposeError> {
    let refused = match Model::from_memory(MAIN, &[(MAIN, &root.write())]) {
        Ok(model) => return Ok(model),
        Err(MujocoError::Load { message, .. }) => message,
        Err(other) => return Err(other.into()),
    };
    if !c.profile.is_urdf() {
        Model::from_xml_file(path)?;
    }
    // Floatsim's own edit is refused: MuJoCo's line is one of floatsim's text, not the user's.
    let what = refused
        .lines()
        .map(|l| l.trim().trim_start_matches("Error:").trim())
        .find(|l| !l.is_empty() && !l.starts_with("Element"))
        .unwrap_or("")
        .to_string();
    Err(c.fail(format!(
        "MuJoCo loads the file, but not with the free joint, camera and options floatsim adds to it ({what}); please report it with the file"
    )))
}

/// Takes out what floatsim sets itself (actuators, keyframes, sensors, options) and what its
/// cabin replaces (the world's own geoms, lights, sites and cameras), each listed in the notes;
/// refuses equality constraints.
fn keep_out_own_elements(
    c: &Composer,
    root: &mut Element,
    notes: &mut Vec<String>,
) -> Result<(), ComposeError> {
    for tag in ["actuator", "keyframe", "sensor", "option"] {
        for e in root.remove_children(|e| e.name == tag) {
            if tag != "option" || !e.attributes.is_empty() || !e.children.is_empty() {
                notes.push(format!(
                    "<{tag}> at line {} (floatsim sets its own)",
                    e.line
                ));
            }
        }
    }
    if let Some(eq) = root
        .elements()
        .filter(|e| e.name == "equality")
        .flat_map(|e| e.elements())
        .next()
    {
        return Err(c.fail(format!(
            "equality constraint <{}{}> at line {}: floatsim's controller treats every joint as free, so constraints that couple joints or bodies are not supported; remove it",
            eq.name,
            eq.attr("name").map(|n| format!(" name=\"{n}\"")).unwrap_or_default(),
            eq.line
        )));
    }
    root.remove_children(|e| e.name == "equality");
    let world = root.child_or_insert("worldbody");
    for e in
        world.remove_children(|e| matches!(e.name.as_str(), "geom" | "light" | "site" | "camera"))
    {
        notes.push(format!(
            "world {} {}at line {} (kept out of the physics: floatsim's cabin replaces it)",
            e.name,
            e.attr("name")
                .map(|n| format!("'{n}' "))
                .unwrap_or_default(),
            e.line
        ));
    }
    Ok(())
}

/// Checks that the robot is one tree under the profile's base body, and gives the base a free
/// joint if it has none.
fn float_the_base(c: &Composer, root: &mut Element) -> Result<(), ComposeError> {
    let base_body = &c.profile.base_body;
    // The free joint floatsim adds is named after the base, unless a joint of the robot is.
    let free_name = if root
        .descendants()
        .iter()
        .any(|e| e.name == "joint" && e.attr("name") == Some(base_body))
    {
        FREE_JOINT.to_string()
    } else {
        base_body.clone()
    };
    let world = root.child_or_insert("worldbody");
    let bodies: Vec<(String, u32)> = world
        .elements()
        .filter(|e| e.name == "body")
        .map(|e| (e.attr("name").unwrap_or("").to_string(), e.line))
        .collect();
    if !bodies.iter().any(|(n, _)| n == base_body) {
        return Err(c.fail(format!(
            "base_body '{}' is not a body at the world level (<worldbody><body name=\"{0}\">); the world-level bodies are: {}",
            base_body,
            bodies.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
        )));
    }
    if let Some((other, line)) = bodies.iter().find(|(n, _)| n != base_body) {
        return Err(c.fail(format!(
            "body '{other}' at line {line} is a second body at the world level: the robot must be one tree under base_body '{base_body}'"
        )));
    }
    let base = world
        .elements_mut()
        .find(|e| e.name == "body")
        .expect("the base body was found above");
    let has_free = base
        .elements()
        .any(|e| e.name == "freejoint" || (e.name == "joint" && e.attr("type") == Some("free")));
    if !has_free {
        base.children.insert(
            0,
            Node::Element(Element::new("freejoint", &[("name", free_name)])),
        );
    }
    Ok(())
}

/// The camera's name: the profile's, or the one floatsim mounts where the profile says.
fn mount_camera(c: &Composer, root: &mut Element) -> Result<String, ComposeError> {
    Ok(match &c.profile.camera {
        CameraSpec::Named(n) => n.clone(),
        CameraSpec::Mounted {
            body,
            pos,
            quat,
            fovy,
        } => {
            let b = root.find_mut("body", body).ok_or_else(|| {
                c.fail(format!("[camera] body '{body}' is not a body of the model"))
            })?;
            b.children.push(Node::Element(Element::new(
                "camera",
                &[
                    ("name", MOUNTED_CAMERA.into()),
                    ("pos", nums(pos)),
                    ("quat", nums(quat)),
                    ("fovy", num(*fovy)),
                ],
            )));
            MOUNTED_CAMERA.into()
        }
    })
}

/// Zero gravity and RK4 at `timestep` [s]; no multisampling of offscreen frames.
fn set_physics(root: &mut Element, timestep: f64) {
    root.children.push(Node::Element(Element::new(
        "option",
        &[
            ("gravity", "0 0 0".into()),
            ("integrator", "RK4".into()),
            ("timestep", num(timestep)),
        ],
    )));
    root.child_or_insert("visual")
        .child_or_insert("quality")
        .attributes
        .push(("offsamples".into(), "0".into()));
}

/// The robot alone at its initial posture (the profile's angles or keyframe, else the model's
/// rest configuration), moved so that its CoM is at the cabin's centre.
fn initial_state(
    c: &Composer,
    alone: &Arc<Model>,
    posture: Posture,
    hinges: &[String],
) -> Result<Data, ComposeError> {
    let mut data = Data::new(alone.clone());
    let angles: Vec<(String, f64)> = match &c.profile.posture {
        Some(PostureSpec::Key(_)) => posture.angles,
        Some(PostureSpec::Angles(a)) => a.iter().map(|(k, v)| (k.clone(), *v)).collect(),
        // The model's rest configuration: qpos0, as Data starts.
        None => Vec::new(),
    };
    for (joint, angle) in c.profile.check_against(alone, hinges, &angles)? {
        let id = alone
            .joint(joint)
            .ok()
            .filter(|_| hinges.contains(joint))
            .ok_or_else(|| {
                c.fail(format!(
                    "[posture] joint '{joint}' is not a hinge of the model (hinges: {})",
                    hinges.join(", ")
                ))
            })?;
        data.qpos_mut()[alone.joint_qposadr(id)] = *angle;
    }
    data.forward();
    let base = alone.body(&c.profile.base_body)?;
    let base_joint = (0..alone.njnt())
        .map(|j| alone.checked::<JointId>(j).expect("index below njnt"))
        .find(|&j| alone.joint_body(j) == base)
        .expect("a free joint was checked above");
    let adr = alone.joint_qposadr(base_joint);
    if let Some(pose) = posture.base {
        data.qpos_mut()[adr..adr + 7].copy_from_slice(&pose);
        data.forward();
    }
    // The CoM at the cabin's centre (a keyframe that already has it there within 1 mm is kept
    // as it is).
    let com =
        Vector3::from_column_slice(&data.subtree_com()[3 * base.index()..3 * base.index() + 3]);
    if com.norm() > 1e-3 {
        for k in 0..3 {
            data.qpos_mut()[adr + k] -= com[k];
        }
        data.forward();
    }
    Ok(data)
}

/// The scene's start: the configuration `qpos` of the robot alone, and the servos' references
/// holding the hinges there; each to the 9 decimals the scene's keyframe was written with
/// before it was set after compiling, so that runs of a profile repeat.
fn initial_state_of(alone: &Model, qpos: &[f64], hinges: &[String]) -> InitialState {
    let written = |v: f64| num(v).parse().unwrap_or(v);
    let ctrl = hinges
        .iter()
        .map(|h| written(qpos[alone.joint_qposadr(alone.joint(h).expect("checked"))]))
        .collect();
    InitialState {
        qpos: qpos.iter().map(|&v| written(v)).collect(),
        ctrl,
    }
}

/// For `CONT`: a weld of each of the profile's feet to the cabin where it is at the start.
fn foot_welds(c: &Composer, alone: &Model, data: &Data) -> Result<Element, ComposeError> {
    let profile = c.profile;
    if profile.feet.is_empty() {
        return Err(c.fail(
            "CONT holds the feet, and the profile names none: add feet = [\"…\", \"…\"]".into(),
        ));
    }
    let mut equality = Element::new("equality", &[]);
    for (i, foot) in profile.feet.iter().enumerate() {
        let b = alone.body(foot)?;
        let p = &data.xpos()[3 * b.index()..3 * b.index() + 3];
        let q = UnitQuaternion::from_matrix(&nalgebra::Matrix3::from_row_slice(
            &data.xmat()[9 * b.index()..9 * b.index() + 9],
        ));
        let name = match i {
            0 => "foot_restraint_left".to_string(),
            1 => "foot_restraint_right".to_string(),
            _ => format!("foot_restraint_{i}"),
        };
        equality.children.push(Node::Element(Element::new(
            "weld",
            &[
                ("name", name),
                ("body1", "world".into()),
                ("body2", foot.clone()),
                (
                    "relpose",
                    format!("{} {}", nums(p), nums(&[q.w, q.i, q.j, q.k])),
                ),
            ],
        )));
    }
    Ok(equality)
}

/// A URDF as MJCF, through MuJoCo's import, with its meshes found first (MuJoCo's import keeps
/// only a mesh's file name: each is handed over in memory under a name of its own, and the MJCF
/// then points at the file on disk). A `<mujoco>` element of the URDF's own is read: floatsim's
/// keys override it, each listed in the notes. MuJoCo refuses inertias that break the triangle
/// inequality (as one link of the public COMAN URDF does); then its `balanceinertia` is asked
/// for, in memory, and the note says so.
fn urdf_text(
    c: &Composer,
    path: &std::path::Path,
    notes: &mut Vec<String>,
) -> Result<String, ComposeError> {
    let urdf = crate::input::read_text(path, "robot URDF", crate::input::MODEL_BYTES)?;
    let mut robot = Element::parse(&urdf).map_err(|e| c.fail(format!("not XML: {e}")))?;
    if robot.name != "robot" {
        return Err(c.fail(format!(
            "the root element is <{}>: not a URDF (<robot>)",
            robot.name
        )));
    }
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    let own = crate::scene::urdf_options::take(&mut robot, notes);
    let meshes = crate::scene::meshes::prepare_urdf(
        &mut robot,
        dir,
        own.meshdir.as_deref(),
        &c.profile.package_dirs(),
        notes,
    )
    .map_err(|e| c.fail(e.to_string()))?;
    let mut assets = Vec::new();
    for (name, file) in &meshes.files {
        assets.push((
            name.clone(),
            crate::input::read_bytes(file, "mesh file", crate::input::MODEL_BYTES)?,
        ));
    }
    let assets: Vec<(&str, &[u8])> = assets
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let with = |balance: bool| -> Result<String, ComposeError> {
        let mut robot = robot.clone();
        robot.children.insert(
            0,
            Node::Element(crate::scene::urdf_options::element(&own, balance)),
        );
        Ok(Model::urdf_to_mjcf(&robot.write(), &assets, &c.file)?)
    };
    let text = match with(false) {
        Err(ComposeError::Model(MujocoError::Load { message, .. }))
            if message.contains("balanceinertia") =>
        {
            notes.push(format!(
                "MuJoCo's balanceinertia adjusted an inertia that breaks the triangle inequality ({})",
                message.replace('\n', " ")
            ));
            with(true)
        }
        other => other,
    }?;
    if meshes.files.is_empty() {
        return Ok(text);
    }
    let mut mjcf = Element::parse(&text).map_err(|e| c.fail(format!("MuJoCo's import: {e}")))?;
    crate::scene::meshes::point_urdf_meshes_at_disk(&mut mjcf, &meshes);
    Ok(mjcf.write())
}

/// The angles of the profile's posture keyframe, by joint name (empty for a table of angles),
/// read from the robot's file loaded as it is.
fn posture_angles(c: &Composer, text: &str) -> Result<Posture, ComposeError> {
    let Some(PostureSpec::Key(key)) = &c.profile.posture else {
        return Ok(Posture::default());
    };
    let model = Model::from_memory(MAIN, &[(MAIN, text)])?;
    let id = model.key(key).map_err(|_| {
        c.fail(format!(
            "[posture] keyframe '{key}' is not in the model (keyframes: {})",
            model.names(ObjectKind::Key).join(", ")
        ))
    })?;
    let q = model.key_qpos(id);
    let mut out = Posture::default();
    for j in 0..model.njnt() {
        let joint: JointId = model.checked(j)?;
        let adr = model.joint_qposadr(joint);
        match model.joint_type(joint)? {
            JointType::Hinge => out
                .angles
                .push((model.name_of(ObjectKind::Joint, j), q[adr])),
            JointType::Free
                if model.name_of(ObjectKind::Body, model.joint_body(joint).index())
                    == c.profile.base_body =>
            {
                out.base = Some(
                    q[adr..adr + 7]
                        .try_into()
                        .expect("a free joint has 7 coordinates"),
                );
            }
            _ => {}
        }
    }
    Ok(out)
}

/// A keyframe's hinge angles, and its base pose if the file's base has a free joint.
#[derive(Default)]
struct Posture {
    angles: Vec<(String, f64)>,
    base: Option<[f64; 7]>,
}

/// Every joint is the base's free joint or a hinge; the hinges' names, in model order.
fn check_joints(c: &Composer, model: &Model) -> Result<Vec<String>, ComposeError> {
    let base = model.body(&c.profile.base_body)?;
    let mut hinges = Vec::new();
    for j in 0..model.njnt() {
        let joint: JointId = model.checked(j)?;
        let name = model.name_of(ObjectKind::Joint, j);
        let body = model.name_of(ObjectKind::Body, model.joint_body(joint).index());
        match model.joint_type(joint)? {
            JointType::Hinge if name.is_empty() => {
                return Err(c.fail(format!("a hinge of body '{body}' has no name: floatsim names servos, columns and postures by joint")));
            }
            JointType::Hinge => hinges.push(name),
            JointType::Free if model.joint_body(joint) == base => {}
            JointType::Free => {
                return Err(c.fail(format!(
                    "joint '{name}' of body '{body}' is a second free joint: the robot must be one tree with one floating base ('{}')",
                    c.profile.base_body
                )));
            }
            kind => {
                return Err(c.fail(format!(
                    "joint '{name}' of body '{body}' is a {} joint: floatsim's controller handles hinges only",
                    format!("{kind:?}").to_lowercase()
                )));
            }
        }
    }
    if hinges.is_empty() {
        return Err(c.fail(format!(
            "the robot has no hinge for the controller to move (floatsim turns a floating robot by moving its hinges; base_body '{}' has only its free joint)",
            c.profile.base_body
        )));
    }
    if let Some(listed) = &c.profile.joints {
        if listed != &hinges {
            return Err(c.fail(format!(
                "joints = {listed:?}: floatsim controls every hinge, in model order ({}); leave joints out or list exactly those",
                hinges.join(", ")
            )));
        }
    }
    Ok(hinges)
}

/// The profile's names exist and are what they should be.
fn check_names(
    c: &Composer,
    model: &Model,
    names: &RobotNames,
    hinges: &[String],
) -> Result<(), ComposeError> {
    let cam = model.camera(&names.camera).map_err(|_| {
        c.fail(format!(
            "camera '{}' is not in the model (cameras: {})",
            names.camera,
            model.names(ObjectKind::Camera).join(", ")
        ))
    })?;
    let base = model.body(&names.base)?;
    if model.body_root(model.camera_body(cam)) != base {
        return Err(c.fail(format!(
            "camera '{}' does not ride on the robot",
            names.camera
        )));
    }
    for f in &names.feet {
        model
            .body(f)
            .map_err(|_| c.fail(format!("foot '{f}' is not a body of the model")))?;
    }
    if let Some(j) = &names.reported_joint {
        if !hinges.contains(j) {
            return Err(c.fail(format!(
                "reported_joint '{j}' is not a hinge (hinges: {})",
                hinges.join(", ")
            )));
        }
    }
    Ok(())
}
