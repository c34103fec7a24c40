//! The local size field h(x) and the pre-splitting of constraint pieces to it.

use super::predicates::{dist, lerp};
use super::SizePoint;

/// Local target edge length h(x) (m).
pub(super) struct SizeField<'a> {
    pub global: f64,
    pub points: &'a [SizePoint],
}

impl SizeField<'_> {
    pub fn at(&self, x: [f64; 2]) -> f64 {
        let mut h = self.global;
        for p in self.points {
            if p.size >= h {
                continue;
            }
            let d = dist(x, p.point);
            let hp = if d <= p.radius {
                p.size
            } else if d < 2.0 * p.radius {
                p.size + (self.global - p.size) * (d - p.radius) / p.radius
            } else {
                continue;
            };
            h = h.min(hp);
        }
        h
    }
}

pub(super) const SQRT3_4: f64 = 0.433_012_701_892_219_3; // sqrt(3)/4

/// Interior points splitting [a, b] into pieces no longer than the local size.
pub(super) fn presplit(a: [f64; 2], b: [f64; 2], h: &SizeField, out: &mut Vec<[f64; 2]>) {
    let len = dist(a, b);
    const SAMPLES: usize = 8;
    let (mut hmin, mut hmax) = (f64::INFINITY, 0.0f64);
    for s in 0..=SAMPLES {
        let hs = h.at(lerp(a, b, s as f64 / SAMPLES as f64));
        hmin = hmin.min(hs);
        hmax = hmax.max(hs);
    }
    if len <= hmin * (1.0 + 1e-9) {
        return;
    }
    if hmax <= 1.5 * hmin || len <= 2.0 * hmin {
        let m = (len / hmin).ceil() as usize;
        for k in 1..m {
            out.push(lerp(a, b, k as f64 / m as f64));
        }
    } else {
        let mid = lerp(a, b, 0.5);
        presplit(a, mid, h, out);
        out.push(mid);
        presplit(mid, b, h, out);
    }
}
