//! `grdf schemes`: the built-in weight schemes and their parameters.

pub fn run() -> Result<(), String> {
    for (name, _, help) in transport::schemes::REGISTRY {
        println!("{name:14} {help}");
    }
    Ok(())
}
