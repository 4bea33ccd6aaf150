//! The budget of a user's MJCF: its files and what they make MuJoCo allocate, checked before
//! MuJoCo reads them (MuJoCo ends the process when an allocation fails).

use std::path::{Path, PathBuf};

use super::{check_file, read_text, InputError, IMAGE_BYTES, MAX_PIXELS, MODEL_BYTES};

/// The most files a scene may span through `<include>`.
pub const MAX_FILES: usize = 64;
/// The largest `<size nstack>` (MuJoCo 2.2 allocates it with every mjData) [numbers].
pub const MAX_STACK: f64 = 64e6;
/// The largest `<size njmax>` and `<size nconmax>`.
pub const MAX_CONSTRAINTS: f64 = 1e5;
/// The largest shadow map side (`<visual><quality shadowsize>`) [px].
pub const MAX_SHADOW: f64 = 8192.0;

/// What in an MJCF exceeds its budget.
#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    /// A file.
    #[error(transparent)]
    File(#[from] InputError),
    /// Not XML.
    #[error("'{}' is not XML: {message}", path.display())]
    Xml {
        /// The file.
        path: PathBuf,
        /// The parser's message (with the line).
        message: String,
    },
    /// An element asks for more than floatsim lets MuJoCo allocate.
    #[error("'{}' line {line}: <{element}> {attribute} = {} is beyond the budget of {limit}", path.display(), super::shown(*value))]
    Element {
        /// The file.
        path: PathBuf,
        /// The line of the element.
        line: u32,
        /// The element, e.g. `texture`.
        element: String,
        /// The attribute(s), e.g. `width × height`.
        attribute: &'static str,
        /// The value asked for.
        value: f64,
        /// What is allowed.
        limit: String,
    },
    /// An attribute of numbers holds NaN or an infinity (MuJoCo reads them, warns, and the
    /// simulation fails later with nothing to say where).
    #[error("'{}' line {line}: <{element}> {attribute} = \"{value}\" holds a number that is not finite", path.display())]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// The line of the element.
        line: u32,
        /// The element, with its name if it has one.
        element: String,
        /// The attribute.
        attribute: String,
        /// Its text.
        value: String,
    },
    /// Too many files, or an include cycle.
    #[error("'{}': {message}", path.display())]
    Includes {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Checks the MJCF at `path` and every file it includes.
pub fn check(path: &Path) -> Result<(), BudgetError> {
    let mut seen = Vec::new();
    let mut dirs = AssetDirs::default();
    check_file_tree(
        path,
        path.parent().unwrap_or(Path::new("")),
        &mut dirs,
        &mut seen,
    )
}

/// `<compiler assetdir meshdir texturedir>`: where MuJoCo looks for asset files.
#[derive(Debug, Default, Clone)]
struct AssetDirs {
    asset: Option<String>,
    mesh: Option<String>,
    texture: Option<String>,
}

/// Attributes that name things (a body may be called `inf`), never numbers.
const NAMES: [&str; 8] = [
    "name",
    "class",
    "childclass",
    "file",
    "prefix",
    "material",
    "texture",
    "target",
];

/// Whether an attribute is a list of numbers of which one is NaN or infinite.
fn is_non_finite_numbers(attribute: &str, value: &str) -> bool {
    if NAMES.contains(&attribute) {
        return false;
    }
    let numbers: Option<Vec<f64>> = value.split_whitespace().map(|t| t.parse().ok()).collect();
    numbers.is_some_and(|n| n.iter().any(|v| !v.is_finite()))
}

/// The text with every `<!-- … -->` comment blanked (newlines kept, so lines stay where they
/// were). MuJoCo's parser accepts `--` inside a comment, which strict XML does not.
fn without_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("<!--") {
        out.push_str(&rest[..start]);
        let body = &rest[start..];
        let end = body.find("-->").map_or(body.len(), |e| e + 3);
        out.extend(
            body[..end]
                .chars()
                .map(|c| if c == '\n' { '\n' } else { ' ' }),
        );
        rest = &body[end..];
    }
    out.push_str(rest);
    out
}

fn check_file_tree(
    path: &Path,
    model_dir: &Path,
    dirs: &mut AssetDirs,
    seen: &mut Vec<PathBuf>,
) -> Result<(), BudgetError> {
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    if seen.contains(&canonical) {
        return Err(BudgetError::Includes {
            path: path.to_path_buf(),
            message: "is included twice (an include cycle or a repeated include)".into(),
        });
    }
    seen.push(canonical);
    if seen.len() > MAX_FILES {
        return Err(BudgetError::Includes {
            path: path.to_path_buf(),
            message: format!("the scene spans more than {MAX_FILES} files"),
        });
    }
    let text = without_comments(&read_text(path, "model file", MODEL_BYTES)?);
    let doc = roxmltree::Document::parse(&text).map_err(|e| BudgetError::Xml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let number = |node: &roxmltree::Node, name: &str| -> Option<f64> {
        node.attribute(name)
            .and_then(|v| v.trim().parse::<f64>().ok())
    };
    let over = |node: &roxmltree::Node, attribute: &'static str, value: f64, limit: String| {
        BudgetError::Element {
            path: path.to_path_buf(),
            line: doc.text_pos_at(node.range().start).row,
            element: node.tag_name().name().to_string(),
            attribute,
            value,
            limit,
        }
    };
    if let Some(c) = doc.descendants().find(|n| n.has_tag_name("compiler")) {
        let set = |slot: &mut Option<String>, name| {
            if let Some(v) = c.attribute(name) {
                *slot = Some(v.to_string());
            }
        };
        set(&mut dirs.asset, "assetdir");
        set(&mut dirs.mesh, "meshdir");
        set(&mut dirs.texture, "texturedir");
    }
    // MuJoCo resolves files relative to the main model's directory, assets also through the
    // compiler's directories. A file not found there is left to MuJoCo to report.
    let asset = |file: &str, dir: &Option<String>| -> Option<PathBuf> {
        let dir = dir.as_ref().or(dirs.asset.as_ref());
        let p = model_dir
            .join(dir.map_or(Path::new(""), Path::new))
            .join(file);
        p.exists().then_some(p)
    };
    for node in doc.descendants().filter(|n| n.is_element()) {
        if let Some(a) = node
            .attributes()
            .find(|a| is_non_finite_numbers(a.name(), a.value()))
        {
            let tag = node.tag_name().name();
            return Err(BudgetError::NotFinite {
                path: path.to_path_buf(),
                line: doc.text_pos_at(node.range().start).row,
                element: match node.attribute("name") {
                    Some(n) => format!("{tag} name=\"{n}\""),
                    None => tag.to_string(),
                },
                attribute: a.name().to_string(),
                value: a.value().to_string(),
            });
        }
        match node.tag_name().name() {
            "include" => {
                if let Some(file) = node.attribute("file") {
                    let mut inner = dirs.clone();
                    check_file_tree(&model_dir.join(file), model_dir, &mut inner, seen)?;
                }
            }
            "texture" => {
                let faces = match node.attribute("type") {
                    Some("cube") | Some("skybox") => 6.0,
                    _ => 1.0,
                };
                if let Some(file) = node.attribute("file").and_then(|f| asset(f, &dirs.texture)) {
                    check_file(&file, "texture file", IMAGE_BYTES)?;
                    if let Ok((w, h)) = image::image_dimensions(&file) {
                        let pixels = w as f64 * h as f64;
                        if pixels > MAX_PIXELS as f64 {
                            return Err(over(
                                &node,
                                "file width × height",
                                pixels,
                                format!("{MAX_PIXELS} pixels"),
                            ));
                        }
                    }
                }
                let (w, h) = (
                    number(&node, "width").unwrap_or(0.0),
                    number(&node, "height").unwrap_or(0.0),
                );
                let pixels = faces * w * h;
                if pixels > MAX_PIXELS as f64 {
                    return Err(over(
                        &node,
                        if faces > 1.0 {
                            "6 faces × width × height"
                        } else {
                            "width × height"
                        },
                        pixels,
                        format!("{MAX_PIXELS} pixels"),
                    ));
                }
            }
            "hfield" => {
                let cells =
                    number(&node, "nrow").unwrap_or(0.0) * number(&node, "ncol").unwrap_or(0.0);
                if cells > MAX_PIXELS as f64 {
                    return Err(over(
                        &node,
                        "nrow × ncol",
                        cells,
                        format!("{MAX_PIXELS} cells"),
                    ));
                }
            }
            "mesh" | "skin" => {
                if let Some(file) = node.attribute("file").and_then(|f| asset(f, &dirs.mesh)) {
                    check_file(&file, "mesh file", MODEL_BYTES)?;
                }
            }
            "size" => {
                if let Some(v) = number(&node, "nstack").filter(|v| *v > MAX_STACK) {
                    return Err(over(&node, "nstack", v, format!("{MAX_STACK:e}")));
                }
                for attribute in ["njmax", "nconmax"] {
                    if let Some(v) = number(&node, attribute).filter(|v| *v > MAX_CONSTRAINTS) {
                        let attribute = if attribute == "njmax" {
                            "njmax"
                        } else {
                            "nconmax"
                        };
                        return Err(over(&node, attribute, v, format!("{MAX_CONSTRAINTS:e}")));
                    }
                }
            }
            "quality" => {
                if let Some(v) = number(&node, "shadowsize").filter(|v| *v > MAX_SHADOW) {
                    return Err(over(&node, "shadowsize", v, format!("{MAX_SHADOW} px")));
                }
            }
            _ => {}
        }
    }
    Ok(())
}
