//! Draw the cable geometry of the LSMS-L35 at one pose (docs/sheave_geometry.png): spans tangent to
//! the 20 mm pulleys and the arcs they wrap.
//!
//! ```text
//! cargo run --release --example sheave_figure -- [OUT.png] [theta1_deg theta2_deg]
//! ```

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .first()
        .cloned()
        .unwrap_or_else(|| "docs/sheave_geometry.png".into());
    let t1: f64 = args.get(1).map_or(Ok(-30.0), |s| s.parse())?;
    let t2: f64 = args.get(2).map_or(Ok(-38.0), |s| s.parse())?;
    let crane = lsms_model::CraneModel::from_file(lsms_model::default_urdf_path())?;
    let png = lsms_record::geometry_figure::geometry_figure_png(
        &crane,
        [0.0, t1.to_radians(), t2.to_radians()],
        None,
    )?;
    lsms_model::files::write_whole(std::path::Path::new(&out), &png)?;
    println!("wrote {out}");
    Ok(())
}
