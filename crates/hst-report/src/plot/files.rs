//! The files of figures: the directory created if missing, each file written
//! atomically under its final name.

use std::path::{Path, PathBuf};

use hst_io::atomic::write_atomic;

use super::target::{render_png, render_svg};
use super::{Content, Figure, FigureError};

/// Creates `dir` and its parents if missing.
pub(crate) fn create_dir(dir: &Path) -> Result<(), FigureError> {
    hst_io::files::create_dir_all(dir).map_err(|source| FigureError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes each of `figures` as `{name}.png` and `{name}.svg` into `dir`
/// (created if missing); returns the paths, PNG then SVG per figure.
pub(crate) fn write_figures<C: Content>(
    dir: &Path,
    figures: &[Figure<C>],
) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let mut written = Vec::with_capacity(2 * figures.len());
    for figure in figures {
        written.extend(write_png_and_svg(dir, figure.frame.name, figure)?);
    }
    Ok(written)
}

/// Renders `figure` and writes `{file_stem}.png` and `{file_stem}.svg` into
/// `dir` (which must exist); returns the two paths, PNG first.
pub(crate) fn write_png_and_svg(
    dir: &Path,
    file_stem: &str,
    figure: &Figure<impl Content>,
) -> Result<[PathBuf; 2], FigureError> {
    let png = render_png(figure)?;
    let png_path = write_file(dir, file_stem, "png", &png)?;
    let svg = render_svg(figure)?;
    let svg_path = write_file(dir, file_stem, "svg", svg.as_bytes())?;
    Ok([png_path, svg_path])
}

fn write_file(dir: &Path, stem: &str, ext: &str, bytes: &[u8]) -> Result<PathBuf, FigureError> {
    let path = dir.join(format!("{stem}.{ext}"));
    write_atomic(&path, bytes).map_err(|source| FigureError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

#[cfg(test)]
pub(crate) mod tests {
    use std::path::PathBuf;

    /// The file names of `paths`.
    pub(crate) fn file_names(paths: &[PathBuf]) -> Vec<String> {
        paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    }
}
