//! OffscreenRenderer: an OSMesa GL context, MuJoCo's mjrContext and mjvScene, RGB + depth readback.

use std::marker::PhantomData;
use std::mem::ManuallyDrop;
use std::os::raw::c_void;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use super::data::Data;
use super::error::MujocoError;
use super::ids::{CameraId, ObjectId};
use super::model::Model;
use super::sys;

/// The most pixels of a frame (supersampling included): the budget of every image floatsim handles.
pub use crate::input::MAX_PIXELS;

/// Render settings: `Fast` (the default: no shadows, no reflections, one sample per pixel) or
/// `High` (shadows, reflections and 2×2 supersampling, for report frames).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RenderQuality {
    /// About 10 ms per 640×480 frame on llvmpipe.
    #[default]
    Fast,
    /// Report quality; several times slower.
    High,
}

/// Where the picture is taken from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// A camera of the model.
    Camera(CameraId),
    /// A free external camera looking at `lookat` [m] from `distance` [m], `azimuth` and `elevation` [deg].
    Orbit {
        /// Point looked at, world frame [m].
        lookat: [f64; 3],
        /// Distance from it [m].
        distance: f64,
        /// Azimuth [deg].
        azimuth: f64,
        /// Elevation [deg].
        elevation: f64,
    },
}

/// One rendered frame, rows top-down.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Width [px].
    pub width: usize,
    /// Height [px].
    pub height: usize,
    /// RGB, 3 bytes per pixel, row-major from the top-left pixel.
    pub rgb: Vec<u8>,
    /// The z-buffer in [0, 1] per pixel, same layout (empty if not asked for); metric depth
    /// comes from [`Frame::depth_at`] or [`Frame::depth_metric`], converted only where needed.
    pub depth_buffer: Vec<f32>,
    /// Near and far clipping planes [m] of the z-buffer.
    pub clip: (f64, f64),
}

impl Frame {
    /// Metric depth along the optical axis [m] of pixel (u, v) (column, row), clamped to the image.
    pub fn depth_at(&self, u: usize, v: usize) -> f64 {
        let (u, v) = (u.min(self.width - 1), v.min(self.height - 1));
        self.metric(self.depth_buffer[v * self.width + u])
    }

    /// Metric depth [m] of every pixel, rows top-down.
    pub fn depth_metric(&self) -> Vec<f32> {
        self.depth_buffer
            .iter()
            .map(|&d| self.metric(d) as f32)
            .collect()
    }

    /// Undoes the perspective z-buffer mapping (MuJoCo's near/far): z = n / (1 − d·(1 − n/f)).
    fn metric(&self, d: f32) -> f64 {
        let (near, far) = self.clip;
        near / (1.0 - d as f64 * (1.0 - near / far))
    }
}

/// The OSMesa context and the pixel buffer it draws into.
struct GlContext {
    ctx: sys::OSMesaContext,
    buffer: Vec<u8>,
    width: i32,
    height: i32,
}

impl GlContext {
    fn make_current(&mut self) -> Result<(), MujocoError> {
        // SAFETY: ctx is a live OSMesa context and buffer holds width·height RGBA bytes.
        let ok = unsafe {
            sys::OSMesaMakeCurrent(
                self.ctx,
                self.buffer.as_mut_ptr() as *mut c_void,
                sys::GL_UNSIGNED_BYTE,
                self.width,
                self.height,
            )
        };
        if ok == 0 {
            Err(MujocoError::Render("OSMesaMakeCurrent failed".into()))
        } else {
            Ok(())
        }
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // SAFETY: ctx was created by OSMesaCreateContextExt and is destroyed once, after the
        // mjrContext that used it (field order of OffscreenRenderer), when a pool lets it
        // go.
        unsafe { sys::OSMesaDestroyContext(self.ctx) }
    }
}

/// Most GL contexts a thread keeps for its next renderers.
const POOLED_CONTEXTS: usize = 2;

/// A thread's GL contexts of its dropped renderers, for its next ones: llvmpipe compiles its
/// shaders once per context (about a third of a short run's fixed cost), so a sweep worker pays
/// that once, not once a run. They stay current on the thread (Mesa frees all it made for a
/// context only if it is destroyed so); when the thread ends they are released from it and go
/// to [`ENDED_THREADS`].
struct ThreadContexts(std::cell::RefCell<Vec<GlContext>>);

thread_local! {
    static CONTEXTS: ThreadContexts = const { ThreadContexts(std::cell::RefCell::new(Vec::new())) };
}

/// The GL contexts of threads that ended, for any thread's next renderers: a sweep's or
/// `reproduce`'s next workers, a Python session's next environments, take them instead of
/// compiling anew.
static ENDED_THREADS: Mutex<Vec<GlContext>> = Mutex::new(Vec::new());

impl Drop for ThreadContexts {
    fn drop(&mut self) {
        let contexts = self.0.take();
        if contexts.is_empty() {
            return;
        }
        // SAFETY: with a null context and buffer, OSMesaMakeCurrent only unbinds this ending
        // thread's current context (one of these or none), so that another thread may make
        // them current.
        unsafe { sys::OSMesaMakeCurrent(std::ptr::null_mut(), std::ptr::null_mut(), 0, 0, 0) };
        let mut ended = ENDED_THREADS.lock().unwrap_or_else(|p| p.into_inner());
        for gl in contexts {
            // As many as can draw at once; any more are destroyed here.
            if ended.len() < crate::cores::available().max(POOLED_CONTEXTS) {
                ended.push(gl);
            }
        }
    }
}

// SAFETY: an OSMesa context may be made current on any thread as long as it is current on at
// most one at a time; a context moves to another thread only through `ENDED_THREADS`, which it
// enters released from the thread that ended.
unsafe impl Send for GlContext {}

/// GL contexts this process has made.
static MADE: AtomicUsize = AtomicUsize::new(0);

/// How many GL contexts this process has made: each one compiles llvmpipe's shaders anew.
pub fn gl_contexts_made() -> usize {
    MADE.load(Ordering::Relaxed)
}

impl GlContext {
    /// A context of this thread's pool, else of a thread that ended, else a new one, drawing
    /// into `width × height` pixels.
    fn take(width: usize, height: usize) -> Result<Self, MujocoError> {
        let pooled = CONTEXTS.with(|c| c.0.borrow_mut().pop()).or_else(|| {
            let mut ended = ENDED_THREADS.lock().unwrap_or_else(|p| p.into_inner());
            ended.pop()
        });
        let mut gl = match pooled {
            Some(gl) => gl,
            None => {
                // SAFETY: OSMesaCreateContextExt has no preconditions; null means failure.
                let ctx = unsafe {
                    sys::OSMesaCreateContextExt(sys::OSMESA_RGBA, 24, 8, 8, std::ptr::null_mut())
                };
                if ctx.is_null() {
                    return Err(MujocoError::Render(
                        "OSMesaCreateContextExt failed (is libosmesa6 installed?)".into(),
                    ));
                }
                MADE.fetch_add(1, Ordering::Relaxed);
                GlContext {
                    ctx,
                    buffer: Vec::new(),
                    width: 0,
                    height: 0,
                }
            }
        };
        if (gl.width, gl.height) != (width as i32, height as i32) {
            gl.buffer = vec![0; width * height * 4];
            (gl.width, gl.height) = (width as i32, height as i32);
        }
        Ok(gl)
    }

    /// Back to this thread's pool (or destroyed, past [`POOLED_CONTEXTS`]).
    fn give_back(self) {
        // At thread exit the pool may be gone already: the context is then destroyed here.
        let _ = CONTEXTS.try_with(|c| {
            let mut pool = c.0.borrow_mut();
            if pool.len() < POOLED_CONTEXTS {
                pool.push(self);
            }
        });
    }
}

/// MuJoCo's GPU-side resources (textures, buffers) for one model.
struct RenderContext(Box<sys::mjrContext>);

impl Drop for RenderContext {
    fn drop(&mut self) {
        // SAFETY: made by mjr_makeContext; OffscreenRenderer::drop made its GL context current.
        unsafe { sys::mjr_freeContext(self.0.as_mut()) }
    }
}

/// MuJoCo's abstract scene (the geoms to draw).
struct Scene(Box<sys::mjvScene>);

impl Drop for Scene {
    fn drop(&mut self) {
        // SAFETY: made by mjv_makeScene, freed once.
        unsafe { sys::mjv_freeScene(self.0.as_mut()) }
    }
}

/// Renders views of one model offscreen. Not `Send`: its GL context is made current on the
/// thread that renders with it; make one renderer per thread.
pub struct OffscreenRenderer {
    // Dropped by hand: MuJoCo's GL resources are freed with the GL context current, then the
    // context goes back to the thread's pool.
    context: ManuallyDrop<RenderContext>,
    scene: Scene,
    option: Box<sys::mjvOption>,
    perturb: Box<sys::mjvPerturb>,
    gl: ManuallyDrop<GlContext>,
    model: Arc<Model>,
    width: usize,
    height: usize,
    quality: RenderQuality,
    /// Whether MuJoCo made the model's shadow map.
    shadow_map: bool,
    _not_send: PhantomData<*const ()>,
}

/// The shadow map's side [px] of a renderer that never casts shadows (MuJoCo still makes one).
const NO_SHADOW_MAP: i32 = 16;

impl OffscreenRenderer {
    /// A renderer for images of `width × height` pixels; the model's offscreen buffer
    /// (`<visual><global offwidth offheight>`) must be at least that large (twice that for `High`).
    pub fn new(
        model: Arc<Model>,
        width: usize,
        height: usize,
        quality: RenderQuality,
    ) -> Result<Self, MujocoError> {
        Self::make(model, width, height, quality, true)
    }

    /// A `Fast` renderer that never casts shadows ([`render_lit`](Self::render_lit) with shadows
    /// is refused), without the model's shadow map (`<visual><quality shadowsize>`, 4096² by
    /// default): the same pixels as [`new`](Self::new)'s `Fast` frames, made sooner.
    pub fn without_shadows(
        model: Arc<Model>,
        width: usize,
        height: usize,
    ) -> Result<Self, MujocoError> {
        Self::make(model, width, height, RenderQuality::Fast, false)
    }

    fn make(
        model: Arc<Model>,
        width: usize,
        height: usize,
        quality: RenderQuality,
        shadow_map: bool,
    ) -> Result<Self, MujocoError> {
        if width == 0 || height == 0 {
            return Err(MujocoError::Render(format!(
                "image size {width}×{height} must be positive"
            )));
        }
        let scale = if quality == RenderQuality::High { 2 } else { 1 };
        let pixels = (width as u128 * scale as u128) * (height as u128 * scale as u128);
        if pixels > MAX_PIXELS as u128 {
            return Err(MujocoError::Render(format!(
                "image {width}×{height}{} is more than the {MAX_PIXELS} pixels floatsim renders",
                if scale > 1 {
                    " (supersampled twice)"
                } else {
                    ""
                }
            )));
        }
        let (offw, offh) = model.offscreen_size();
        if width * scale > offw || height * scale > offh {
            return Err(MujocoError::Render(format!(
                "image {}×{} is larger than the model's offscreen buffer {offw}×{offh}; raise <visual><global offwidth=.. offheight=..> in the MJCF",
                width * scale,
                height * scale
            )));
        }
        let mut gl = GlContext::take(offw, offh)?;
        gl.make_current()?;

        // SAFETY: the structs are plain data; the mjv/mjr default functions initialise them,
        // the make functions allocate with the model (live) while our GL context is current.
        let (context, scene, option, perturb) = unsafe {
            let mut option: Box<sys::mjvOption> = Box::new_zeroed().assume_init();
            sys::mjv_defaultOption(option.as_mut());
            let mut perturb: Box<sys::mjvPerturb> = Box::new_zeroed().assume_init();
            sys::mjv_defaultPerturb(perturb.as_mut());
            let mut scene: Box<sys::mjvScene> = Box::new_zeroed().assume_init();
            sys::mjv_defaultScene(scene.as_mut());
            sys::mjv_makeScene(model.as_ptr(), scene.as_mut(), max_geoms(&model));
            let mut context: Box<sys::mjrContext> = Box::new_zeroed().assume_init();
            sys::mjr_defaultContext(context.as_mut());
            // A copy of the model's struct (its arrays shared, only read) whose shadow map is
            // as small as can be when this renderer never casts shadows.
            let mut lit: sys::mjModel = *model.as_ptr();
            if !shadow_map {
                lit.vis.quality.shadowsize = lit.vis.quality.shadowsize.min(NO_SHADOW_MAP);
            }
            sys::mjr_makeContext(&lit, context.as_mut(), 100);
            sys::mjr_setBuffer(sys::mjtFramebuffer::mjFB_OFFSCREEN as i32, context.as_mut());
            (RenderContext(context), Scene(scene), option, perturb)
        };
        if context.0.currentBuffer != sys::mjtFramebuffer::mjFB_OFFSCREEN as i32 {
            return Err(MujocoError::Render(
                "MuJoCo could not select its offscreen framebuffer".into(),
            ));
        }
        let mut renderer = OffscreenRenderer {
            context: ManuallyDrop::new(context),
            scene,
            option,
            perturb,
            gl: ManuallyDrop::new(gl),
            model,
            width,
            height,
            quality,
            shadow_map,
            _not_send: PhantomData,
        };
        renderer.apply_quality();
        Ok(renderer)
    }

    fn apply_quality(&mut self) {
        let on = (self.quality == RenderQuality::High) as u8;
        self.scene.0.flags[sys::mjtRndFlag__mjRND_SHADOW as usize] = on;
        self.scene.0.flags[sys::mjtRndFlag__mjRND_REFLECTION as usize] = on;
        self.scene.0.flags[sys::mjtRndFlag__mjRND_SKYBOX as usize] = 0;
    }

    /// Image size [px].
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Renders `view` of the state `data` (whose kinematics must be current, e.g. after
    /// `mj_forward`); depth is read back only if `with_depth`.
    pub fn render(
        &mut self,
        data: &mut Data,
        view: View,
        with_depth: bool,
    ) -> Result<Frame, MujocoError> {
        self.render_lit(data, view, with_depth, false)
    }

    /// MuJoCo's camera for `view`: a fixed camera of the model, or a free one orbiting `lookat`.
    fn camera(&self, view: View) -> Result<sys::mjvCamera, MujocoError> {
        let mut camera = sys::mjvCamera {
            type_: 0,
            fixedcamid: -1,
            trackbodyid: -1,
            lookat: [0.0; 3],
            distance: 2.0,
            azimuth: 90.0,
            elevation: -20.0,
        };
        match view {
            View::Camera(id) => {
                let id = self.model.checked::<CameraId>(id.index())?;
                camera.type_ = sys::mjtCamera::mjCAMERA_FIXED as i32;
                camera.fixedcamid = id.index() as i32;
            }
            View::Orbit {
                lookat,
                distance,
                azimuth,
                elevation,
            } => {
                camera.type_ = sys::mjtCamera::mjCAMERA_FREE as i32;
                camera.lookat = lookat;
                camera.distance = distance;
                camera.azimuth = azimuth;
                camera.elevation = elevation;
            }
        }
        Ok(camera)
    }

    /// As [`render`](Self::render), with every light casting shadows if `shadows` (whatever the
    /// model and the quality say): for external views, where the robot's shadow on the floor
    /// shows that it floats. Several times slower.
    pub fn render_lit(
        &mut self,
        data: &mut Data,
        view: View,
        with_depth: bool,
        shadows: bool,
    ) -> Result<Frame, MujocoError> {
        if !Arc::ptr_eq(data.model_arc(), &self.model) {
            return Err(MujocoError::Render(
                "the Data belongs to another Model than the renderer".into(),
            ));
        }
        if shadows && !self.shadow_map {
            return Err(MujocoError::Render(
                "this renderer was made without a shadow map and cannot cast shadows".into(),
            ));
        }
        let mut camera = self.camera(view)?;
        self.gl.make_current()?;
        let scale = if self.quality == RenderQuality::High {
            2
        } else {
            1
        };
        let (w, h) = (self.width * scale, self.height * scale);
        let viewport = sys::mjrRect {
            left: 0,
            bottom: 0,
            width: w as i32,
            height: h as i32,
        };
        let mut rgb = vec![0u8; w * h * 3];
        let mut depth = if with_depth {
            vec![0f32; w * h]
        } else {
            Vec::new()
        };
        // SAFETY: model, data, option, perturb, camera and scene are live and belong together;
        // our GL context is current; the buffers hold w·h pixels of the requested viewport.
        unsafe {
            sys::mjv_updateScene(
                self.model.as_ptr(),
                data.as_mut_ptr(),
                self.option.as_ref(),
                self.perturb.as_ref(),
                &mut camera,
                sys::mjtCatBit::mjCAT_ALL as i32,
                self.scene.0.as_mut(),
            );
        }
        let shadow_flag = sys::mjtRndFlag__mjRND_SHADOW as usize;
        let quality_shadows = self.scene.0.flags[shadow_flag];
        if shadows {
            // mjv_updateScene copied the model's lights; this frame's copies cast shadows.
            let scene = self.scene.0.as_mut();
            let n = (scene.nlight.max(0) as usize).min(scene.lights.len());
            for light in &mut scene.lights[..n] {
                light.castshadow = 1;
            }
            scene.flags[shadow_flag] = 1;
        }
        // SAFETY: as above.
        unsafe {
            sys::mjr_render(viewport, self.scene.0.as_mut(), self.context.0.as_ref());
            sys::mjr_readPixels(
                rgb.as_mut_ptr(),
                if with_depth {
                    depth.as_mut_ptr()
                } else {
                    std::ptr::null_mut()
                },
                viewport,
                self.context.0.as_ref(),
            );
        }
        self.scene.0.flags[shadow_flag] = quality_shadows;
        let clip = self.model.clip_planes();
        flip_rows(&mut rgb, w * 3);
        flip_rows(&mut depth, w);
        if scale == 1 {
            return Ok(Frame {
                width: w,
                height: h,
                rgb,
                depth_buffer: depth,
                clip,
            });
        }
        Ok(Frame {
            width: self.width,
            height: self.height,
            rgb: downsample(&rgb, w, h, 3, scale),
            // The z-buffer is monotonic in depth: its minimum is the nearest sample.
            depth_buffer: if with_depth {
                downsample_min(&depth, w, h, scale)
            } else {
                Vec::new()
            },
            clip,
        })
    }
}

impl Drop for OffscreenRenderer {
    fn drop(&mut self) {
        // mjr_freeContext must run with our context current (another renderer of this thread
        // may have made its own current since).
        let _ = self.gl.make_current();
        // SAFETY: both fields are dropped here once and never used again; the mjrContext is
        // freed while its GL context is current and before that context is given back.
        unsafe {
            ManuallyDrop::drop(&mut self.context);
            ManuallyDrop::take(&mut self.gl).give_back();
        }
    }
}

/// Room in the abstract scene for every geom of the model and MuJoCo's decorations, so that no
/// geom (the pattern's dots are the last ones) is dropped for want of space.
fn max_geoms(model: &Model) -> i32 {
    (2 * model.ngeom() + 1000).min(i32::MAX as usize) as i32
}

/// OpenGL reads rows bottom-up; images are top-down: swaps the rows of `row` elements in place.
fn flip_rows<T>(pixels: &mut [T], row: usize) {
    if row == 0 {
        return;
    }
    let rows = pixels.len() / row;
    let (top, rest) = pixels.split_at_mut(rows / 2 * row);
    // With an odd count the middle row, first in `rest`, stays.
    let bottom = &mut rest[(rows % 2) * row..];
    for (a, b) in top
        .chunks_exact_mut(row)
        .zip(bottom.chunks_exact_mut(row).rev())
    {
        a.swap_with_slice(b);
    }
}

/// Box-filters `scale × scale` blocks (supersampling anti-aliasing).
fn downsample(pixels: &[u8], w: usize, h: usize, channels: usize, scale: usize) -> Vec<u8> {
    let (ow, oh) = (w / scale, h / scale);
    let mut out = vec![0u8; ow * oh * channels];
    for y in 0..oh {
        for x in 0..ow {
            for c in 0..channels {
                let mut sum = 0u32;
                for dy in 0..scale {
                    for dx in 0..scale {
                        sum +=
                            pixels[((y * scale + dy) * w + x * scale + dx) * channels + c] as u32;
                    }
                }
                out[(y * ow + x) * channels + c] =
                    ((sum + (scale * scale / 2) as u32) / (scale * scale) as u32) as u8;
            }
        }
    }
    out
}

/// Depth of a supersampled block: the nearest sample (averaging depths across an edge invents surfaces).
fn downsample_min(depth: &[f32], w: usize, h: usize, scale: usize) -> Vec<f32> {
    let (ow, oh) = (w / scale, h / scale);
    let mut out = vec![f32::INFINITY; ow * oh];
    for y in 0..oh {
        for x in 0..ow {
            for dy in 0..scale {
                for dx in 0..scale {
                    let d = depth[(y * scale + dy) * w + x * scale + dx];
                    let o = &mut out[y * ow + x];
                    *o = o.min(d);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::flip_rows;

    #[test]
    fn rows_flip_in_place_whether_their_count_is_odd_or_even() {
        for rows in [0usize, 1, 2, 3, 6, 7] {
            let mut v: Vec<usize> = (0..rows * 3).collect();
            flip_rows(&mut v, 3);
            let expected: Vec<usize> = (0..rows).rev().flat_map(|r| r * 3..r * 3 + 3).collect();
            assert_eq!(v, expected, "{rows} rows");
        }
    }
}
