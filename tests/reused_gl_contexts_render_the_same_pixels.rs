//! A renderer on a thread's reused GL context (another model's, freed before), one made
//! without the shadow map, and a fresh one render the same camera frame byte for byte; the one
//! without a shadow map refuses to cast shadows, saying why.

mod common;

use floatsim::mujoco::{OffscreenRenderer, RenderQuality, View};
use floatsim::vision::pinhole::IMAGE_SIZE;

#[test]
fn reused_and_shadowless_renderers_give_the_fresh_renderers_bytes() {
    let (w, h) = IMAGE_SIZE;
    // A thread of its own: its pool of GL contexts starts empty.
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
