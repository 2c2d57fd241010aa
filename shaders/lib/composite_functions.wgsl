// Front-to-back compositing: the one "over" operator of every march and of the background.

// `c` (premultiplied rgb, alpha) composited behind the premultiplied accumulation `acc`.
fn over(acc: vec4<f32>, c: vec4<f32>) -> vec4<f32> {
    return acc + (1.0 - acc.a) * c;
}
