//! A renderer on a reused GL context (another model's, freed before, on the same thread or on
//! another), one made without the shadow map, and a fresh one render the same camera frame byte
//! for byte; the one without a shadow map refuses to cast shadows, saying why. Two renderers at
//! once make one context more than one renderer does, and no more.

mod common;

use floatsim::mujoco::{gl_contexts_made, OffscreenRenderer, RenderQuality, View};
use floatsim::vision::pinhole::IMAGE_SIZE;

/// The camera's first frame (colours, depths) by a new renderer of a new model.
fn camera_frame() -> (Vec<u8>, Vec<f32>) {
    let (w, h) = IMAGE_SIZE;
    let (model, robot) = common::cabin();
    let mut d = common::initial_state(&model, &robot);
    let mut renderer = OffscreenRenderer::new(model.clone(), w, h, RenderQuality::Fast).unwrap();
    let frame = renderer
        .render(&mut d, View::Camera(robot.camera), true)
        .unwrap();
    (frame.rgb, frame.depth_buffer)
}

// The only test of this binary: the count of contexts made is this test's alone.
#[test]
fn reused_and_shadowless_renderers_give_the_fresh_renderers_bytes() {
    let (w, h) = IMAGE_SIZE;
    assert_eq!(gl_contexts_made(), 0, "no renderer yet");
    let frames = std::thread::spawn(move || {
        let mut frames = Vec::new();
        for shadow_map in [true, false, true, false] {
            // A model of its own each time, as each run of a sweep compiles its own.
            let (model, robot) = common::cabin();
            let mut d = common::initial_state(&model, &robot);
            let mut renderer = if shadow_map {
                OffscreenRenderer::new(model.clone(), w, h, RenderQuality::Fast).unwrap()
            } else {
                OffscreenRenderer::without_shadows(model.clone(), w, h).unwrap()
            };
            let frame = renderer
                .render(&mut d, View::Camera(robot.camera), true)
                .unwrap();
            if !shadow_map {
                let e = renderer
                    .render_lit(&mut d, View::Camera(robot.camera), false, true)
                    .unwrap_err()
                    .to_string();
                assert!(e.contains("without a shadow map"), "{e}");
            }
            frames.push((frame.rgb, frame.depth_buffer));
        }
        frames
    })
    .join()
    .unwrap();
    assert_eq!(
        gl_contexts_made(),
        1,
        "one renderer at a time reuses one context"
    );
    let mut frames = frames;
    // Other threads take the context the first one gave back; two at once make a second one.
    frames.push(std::thread::spawn(camera_frame).join().unwrap());
    assert_eq!(gl_contexts_made(), 1, "the next thread reused it");
    let barrier = std::sync::Barrier::new(2);
    let both = std::thread::scope(|s| {
        let at_once = || {
            let (w, h) = IMAGE_SIZE;
            let (model, robot) = common::cabin();
            let mut d = common::initial_state(&model, &robot);
            let mut r = OffscreenRenderer::new(model.clone(), w, h, RenderQuality::Fast).unwrap();
            // Both renderers are alive before either renders.
            barrier.wait();
            let f = r.render(&mut d, View::Camera(robot.camera), true).unwrap();
            (f.rgb, f.depth_buffer)
        };
        let other = s.spawn(at_once);
        let mine = at_once();
        [mine, other.join().unwrap()]
    });
    assert_eq!(
        gl_contexts_made(),
        2,
        "two renderers at once: one context more"
    );
    frames.extend(both);
    frames.push(camera_frame());
    assert_eq!(gl_contexts_made(), 2, "then both are reused");
    let colours: std::collections::HashSet<&[u8]> = frames[0].0.chunks_exact(3).collect();
    assert!(
        colours.len() > 10,
        "a scene, not a blank frame: {} colours",
        colours.len()
    );
    for (k, f) in frames.iter().enumerate().skip(1) {
        assert!(
            f.0 == frames[0].0,
            "frame {k}: other colours than the fresh renderer's"
        );
        assert!(
            f.1 == frames[0].1,
            "frame {k}: other depths than the fresh renderer's"
        );
    }
}
