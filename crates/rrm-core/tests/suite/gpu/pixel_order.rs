//! The persistent buffer in a window's byte order (`Renderer::with_gpu_order`): BGRA bytes on
//! the GPU, the same RGBA images from every readback.

use rrm_core::gpu::Gpu;
use rrm_core::render::PixelOrder;
use rrm_core::schedule::Mode;
use rrm_core::{scene, Renderer, ScheduleConfig};

const W: u32 = 96;
const H: u32 = 64;

fn raw_pixels(r: &Renderer) -> Vec<u8> {
    let gpu = r.gpu();
    let bytes = u64::from(W * H * 4);
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(r.display_buffers().0, 0, &staging, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    gpu.read_buffer(&staging, bytes).unwrap()
}

#[test]
fn a_bgra_buffer_holds_the_rgba_image_swapped_and_reads_back_as_rgba() {
    let gpu = Gpu::open("auto").unwrap();
    let s = scene::whitted(3);
    let mut rgba = Renderer::with_gpu(s.clone(), W, H, gpu.clone()).unwrap();
    let mut bgra = Renderer::with_gpu_order(s, W, H, gpu, PixelOrder::Bgra).unwrap();
    let degraded = ScheduleConfig {
        mode: Mode::Degraded,
        ..ScheduleConfig::default()
    };
    let reproject = ScheduleConfig {
        reproject: true,
        ..ScheduleConfig::default()
    };
    for cfg in [ScheduleConfig::default(), degraded, reproject] {
        for r in [&mut rgba, &mut bgra] {
            r.configure(cfg.clone()).unwrap();
        }
        for _ in 0..3 {
            let (a, b) = (rgba.step(true).unwrap(), bgra.step(true).unwrap());
            assert_eq!(a, b, "step() reads back RGBA in both orders ({cfg:?})");
        }
        let (a, b) = (raw_pixels(&rgba), raw_pixels(&bgra));
        let swapped: Vec<u8> = a
            .chunks_exact(4)
            .flat_map(|p| [p[2], p[1], p[0], p[3]])
            .collect();
        assert!(
            a != swapped,
            "the image must have colour for the test to mean anything"
        );
        assert_eq!(b, swapped, "the GPU buffer is BGRA ({cfg:?})");
    }
    assert_eq!(rgba.render_full().unwrap(), bgra.render_full().unwrap());
}
