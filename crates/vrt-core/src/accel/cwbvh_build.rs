//! The one way vrt builds an obvhs CWBVH: PLOC over the primitives' boxes, reinsertion, then
//! the 8-wide conversion, called as obvhs's parts (`PlocBuilder::build`, `ReinsertionOptimizer`,
//! `bvh2_to_cwbvh`) instead of its `build_cwbvh*` helpers.
//!
//! Those helpers time themselves with `std::time::Instant::now()`, which panics on
//! `wasm32-unknown-unknown` (no clock in std there); this seam does the same steps without a
//! clock, natively and on the web alike, so both build the same trees. Callers that want the
//! build time measure around it. Spatial pre-splits are not offered: vrt never uses them (a
//! triangle must sit in one leaf, `build.rs`), and `build_cwbvh` ignores them too.

use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::CwBvh;
use obvhs::ploc::PlocBuilder;
use obvhs::{Boundable, BvhBuildParams};

/// The CWBVH of `prims` with `params` (its `pre_split` ignored): the tree obvhs's
/// `build_cwbvh(prims, params, _)` and `build_cwbvh_from_tris` (without pre-splits) build.
pub fn build_cwbvh<T: Boundable>(prims: &[T], params: BvhBuildParams) -> CwBvh {
    let mut bvh2 = PlocBuilder::with_capacity(prims.len()).build(
        params.ploc_search_distance,
        prims,
        (0..prims.len() as u32).collect::<Vec<_>>(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
    bvh2_to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, 3), true, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;
    use obvhs::aabb::Aabb;
    use obvhs::triangle::Triangle;
    use std::time::Duration;

    /// Deterministic scattered triangles (a small LCG, so the test needs no seed crate).
    fn triangles(n: usize) -> Vec<Triangle> {
        let mut s = 0x2545_f491_u32;
        let mut r = move || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        (0..n)
            .map(|_| {
                let c = Vec3A::new(r(), r(), r()) * 10.0;
                let mut v = || c + Vec3A::new(r(), r(), r()) * 0.5;
                Triangle { v0: v(), v1: v(), v2: v() }
            })
            .collect()
    }

    fn same(a: &CwBvh, b: &CwBvh) {
        assert_eq!(a.nodes.len(), b.nodes.len(), "node count");
        assert_eq!(bytemuck::cast_slice::<_, u8>(&a.nodes), bytemuck::cast_slice::<_, u8>(&b.nodes), "node bytes");
        assert_eq!(a.primitive_indices, b.primitive_indices, "primitive order");
    }

    /// The seam builds byte for byte the trees of obvhs's timed helpers, for triangles (the
    /// BLAS path) and for boxes (the TLAS path), with each preset vrt uses.
    #[test]
    fn equals_obvhs_helpers() {
        let tris = triangles(3000);
        let boxes: Vec<Aabb> = tris.iter().map(|t| t.aabb()).collect();
        for params in [BvhBuildParams::fast_build(), BvhBuildParams::medium_build()] {
            let params = BvhBuildParams { pre_split: false, ..params };
            let mut t = Duration::ZERO;
            let ours = build_cwbvh(&tris, params);
            assert!(ours.nodes.len() > 1, "a real tree");
            same(&ours, &obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, params, &mut t));
            same(&build_cwbvh(&boxes, params), &obvhs::cwbvh::builder::build_cwbvh(&boxes, params, &mut t));
        }
    }
}
