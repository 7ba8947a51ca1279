//! `serpens export-mjcf`: a scene's robot written as a MuJoCo model.

use super::*;

/// Write `path`'s robot as MJCF to `output` (see [`mjcf`]); warn of what MJCF cannot hold.
pub(crate) fn export_mjcf(path: &std::path::Path, output: &std::path::Path) -> Result<(), Failure> {
    refuse_overwriting_input("scene", path, &[("-o", output)])?;
    let scene = load(path, false)?;
    let mut file = output::OutputFile::create(output).map_err(bad_input)?;
    file.write_all(mjcf::mjcf(&scene).as_bytes()).map_err(run_failure)?;
    file.finish().map_err(run_failure)?;
    if let [first, _, ..] = scene.robots() {
        eprintln!(
            "warning: {}: the scene places {} robots; the model is of the first, `{}`",
            scene.origin,
            scene.robots().len(),
            first.name
        );
    }
    if scene.body().friction.anisotropic.is_some() {
        eprintln!(
            "warning: {}: anisotropic friction has no MJCF equivalent; the model uses the isotropic coefficient",
            scene.origin
        );
    }
    for r in mjcf::mujoco_fluid(&scene.terrain().media).1 {
        let m = &scene.terrain().media[r];
        eprintln!(
            "warning: {}: media[{r}] ({}) has no MJCF equivalent (MuJoCo's fluid fills the whole scene, without friction regions): left out",
            scene.origin,
            m.medium.kind()
        );
    }
    emit(&format!(
        "{}: {} joints, {} actuators\n",
        output.display(),
        scene.body().joints.len(),
        scene.body().joints.len()
    ));
    Ok(())
}
