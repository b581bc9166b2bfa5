use transport::{Render, RenderSettings, parse_scheme};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = scene::load(std::path::Path::new(&args[1])).unwrap();
    let scheme = parse_scheme(&args[2]).unwrap();
    let spp: u32 = args[3].parse().unwrap();
    let mut r = Render::new(&scene, scheme.as_ref(), RenderSettings::default());
    let t = std::time::Instant::now();
    for _ in 0..spp { r.pass(); }
    let img = r.image();
    let mut m = glam::DVec3::ZERO;
    for p in &img { m += p.as_dvec3(); }
    m /= img.len() as f64;
    println!("mean {m:?} secs {:.2} rays {:?} nonfinite {}", t.elapsed().as_secs_f64(), r.counts, r.nonfinite);
    if args.len() < 5 { return; }
    // PFM-free quick dump: PPM with gamma
    let (w,h)=(scene.camera.width, scene.camera.height);
    let mut out = format!("P3\n{w} {h}\n255\n");
    for p in &img { for c in [p.x,p.y,p.z] { out += &format!("{} ", ((c.max(0.0).min(1.0)).powf(1.0/2.2)*255.0) as u8); } out+="\n"; }
    std::fs::write(&args[4], out).unwrap();
}
