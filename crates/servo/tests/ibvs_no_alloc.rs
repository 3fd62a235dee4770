//! IBVS steps without touching the heap (its normal equations are a fixed 6×6 problem and its
//! error buffer is allocated at construction). Counted with a global allocator wrapper; this
//! test binary holds only this test so no other thread allocates meanwhile.

use geometry::{Pose, Vec3};
use servo::testing::{depths, image, SetUp};
use servo::{DepthMode, IbvsParams, Measurement, Method, MethodParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ibvs_step_does_not_allocate() {
    let pose = Pose::from_thetau(Vec3::new(0.1, -0.05, -0.2), Vec3::new(0.1, 0.2, -0.3));
    let set_up = SetUp::table1(&pose);
    let image = image(&pose, &set_up.points);
    let depths = depths(&pose, &set_up.points);
    let ctx = set_up.context(true);
    for depth in [DepthMode::Current, DepthMode::Desired, DepthMode::Mean] {
        let params = MethodParams {
            ibvs: IbvsParams {
                depth,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut law = Method::Ibvs.build(&ctx, &params).unwrap();
        let m = Measurement {
            points: &image,
            depths: Some(&depths),
        };
        law.step(&m, 0.033).unwrap();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for _ in 0..100 {
            std::hint::black_box(law.step(&m, 0.033).unwrap());
        }
        assert_eq!(
            ALLOCATIONS.load(Ordering::SeqCst),
            before,
            "depth = {depth:?}"
        );
    }
}
