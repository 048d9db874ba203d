//! `stewart link`: the URL fragment that opens the browser app on a scenario and view.

use clap::Args;

use crate::args::ModelArgs;
use crate::error::CliError;

/// Arguments of `stewart link`.
#[derive(Debug, Args)]
pub struct LinkArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The view to open (time, modes, frf, whatif, derive, motor, sysid).
    #[arg(long)]
    view: Option<String>,
}

/// Prints the fragment.
pub fn run(a: &LinkArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    if let Some(v) = &a.view
        && !v.chars().all(|c| c.is_ascii_alphanumeric())
    {
        return Err(CliError::Usage(format!(
            "--view '{v}' must be a name such as time, modes or frf"
        )));
    }
    println!("{}", scenario.to_fragment(a.view.as_deref()));
    Ok(())
}
