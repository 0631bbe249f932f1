//! Write a member of the LSMS family: the URDF (default the built-in L35) scaled by a factor in
//! every length, with its spools and cables scaled to match ([`lsms_model::family`]).
//!
//! ```text
//! cargo run --release --example scale_family -- FACTOR OUT.urdf [IN.urdf]
//! ```

use lsms_model::family::scale_urdf_text;
use lsms_model::files::{read_input, write_whole};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (factor, out) = match &args[..] {
        [f, o] | [f, o, _] => (f.parse::<f64>()?, std::path::PathBuf::from(o)),
        _ => return Err("usage: scale_family FACTOR OUT.urdf [IN.urdf]".into()),
    };
    let input = args
        .get(2)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(lsms_model::default_urdf_path);
    let text = read_input(&input)?;
    let scaled = scale_urdf_text(&text, factor)?;
    lsms_model::CraneModel::from_urdf_str(&scaled)?;
    write_whole(&out, scaled.as_bytes())?;
    eprintln!("wrote {} ({}x {})", out.display(), factor, input.display());
    Ok(())
}
