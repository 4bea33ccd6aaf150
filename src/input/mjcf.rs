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

/// Checks the file at `path` (found from `model_dir`, the main model's directory, with the
/// compiler's directories `dirs` so far) and the files it includes; `seen` holds the files
/// checked so far.
fn check_file_tree(
    path: &Path,
    model_dir: &Path,
    dirs: &mut AssetDirs,
    seen: &mut Vec<PathBuf>,
) -> Result<(), BudgetError> {
    note_file(path, seen)?;
    let text = without_comments(&read_text(path, "model file", MODEL_BYTES)?);
    let doc = roxmltree::Document::parse(&text).map_err(|e| BudgetError::Xml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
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
    let file = ModelFile {
        path,
        model_dir,
        dirs,
        doc: &doc,
    };
    for node in doc.descendants().filter(|n| n.is_element()) {
        file.check_numbers(&node)?;
        if node.has_tag_name("include") {
            if let Some(included) = node.attribute("file") {
                let mut inner = file.dirs.clone();
                check_file_tree(&model_dir.join(included), model_dir, &mut inner, seen)?;
            }
        } else {
            file.check_budget(&node)?;
        }
    }
    Ok(())
}

/// Adds `path` to the files `seen`: each at most once, at most [`MAX_FILES`] of them.
fn note_file(path: &Path, seen: &mut Vec<PathBuf>) -> Result<(), BudgetError> {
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
    Ok(())
}

/// One file of a scene, parsed, with where its assets are looked for.
struct ModelFile<'a, 'input> {
    path: &'a Path,
    model_dir: &'a Path,
    dirs: &'a AssetDirs,
    doc: &'a roxmltree::Document<'input>,
}

impl ModelFile<'_, '_> {
    fn line(&self, node: &roxmltree::Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn number(node: &roxmltree::Node, name: &str) -> Option<f64> {
        node.attribute(name)
            .and_then(|v| v.trim().parse::<f64>().ok())
    }

    fn over(
        &self,
        node: &roxmltree::Node,
        attribute: &'static str,
        value: f64,
        limit: String,
    ) -> BudgetError {
        BudgetError::Element {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: node.tag_name().name().to_string(),
            attribute,
            value,
            limit,
        }
    }

    /// The asset file `file` on disk, if it is there. MuJoCo resolves files relative to the
    /// main model's directory, assets also through the compiler's directories (`dir` for its
    /// kind); a file not found there is left to MuJoCo to report.
    fn asset(&self, file: &str, dir: &Option<String>) -> Option<PathBuf> {
        let dir = dir.as_ref().or(self.dirs.asset.as_ref());
        let p = self
            .model_dir
            .join(dir.map_or(Path::new(""), Path::new))
            .join(file);
        p.exists().then_some(p)
    }

    /// No attribute of numbers of `node` holds NaN or an infinity.
    fn check_numbers(&self, node: &roxmltree::Node) -> Result<(), BudgetError> {
        let Some(a) = node
            .attributes()
            .find(|a| is_non_finite_numbers(a.name(), a.value()))
        else {
            return Ok(());
        };
        let tag = node.tag_name().name();
        Err(BudgetError::NotFinite {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: match node.attribute("name") {
                Some(n) => format!("{tag} name=\"{n}\""),
                None => tag.to_string(),
            },
            attribute: a.name().to_string(),
            value: a.value().to_string(),
        })
    }

    /// What `node` makes MuJoCo allocate is within its budget.
    fn check_budget(&self, node: &roxmltree::Node) -> Result<(), BudgetError> {
        let number = |name| Self::number(node, name);
        match node.tag_name().name() {
            "texture" => self.check_texture(node)?,
            "hfield" => {
                let cells = number("nrow").unwrap_or(0.0) * number("ncol").unwrap_or(0.0);
                if cells > MAX_PIXELS as f64 {
                    let limit = format!("{MAX_PIXELS} cells");
                    return Err(self.over(node, "nrow × ncol", cells, limit));
                }
            }
            "mesh" | "skin" => {
                if let Some(file) = node
                    .attribute("file")
                    .and_then(|f| self.asset(f, &self.dirs.mesh))
                {
                    check_file(&file, "mesh file", MODEL_BYTES)?;
                }
            }
            "size" => {
                if let Some(v) = number("nstack").filter(|v| *v > MAX_STACK) {
                    return Err(self.over(node, "nstack", v, format!("{MAX_STACK:e}")));
                }
                for attribute in ["njmax", "nconmax"] {
                    if let Some(v) = number(attribute).filter(|v| *v > MAX_CONSTRAINTS) {
                        let limit = format!("{MAX_CONSTRAINTS:e}");
                        return Err(self.over(node, attribute, v, limit));
                    }
                }
            }
            "quality" => {
                if let Some(v) = number("shadowsize").filter(|v| *v > MAX_SHADOW) {
                    return Err(self.over(node, "shadowsize", v, format!("{MAX_SHADOW} px")));
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// A texture's file and the pixels it asks for are within their budgets.
    fn check_texture(&self, node: &roxmltree::Node) -> Result<(), BudgetError> {
        let faces = match node.attribute("type") {
            Some("cube") | Some("skybox") => 6.0,
            _ => 1.0,
        };
        let limit = || format!("{MAX_PIXELS} pixels");
        if let Some(file) = node
            .attribute("file")
            .and_then(|f| self.asset(f, &self.dirs.texture))
        {
            check_file(&file, "texture file", IMAGE_BYTES)?;
            if let Ok((w, h)) = image::image_dimensions(&file) {
                let pixels = w as f64 * h as f64;
                if pixels > MAX_PIXELS as f64 {
                    return Err(self.over(node, "file width × height", pixels, limit()));
                }
            }
        }
        let w = Self::number(node, "width").unwrap_or(0.0);
        let h = Self::number(node, "height").unwrap_or(0.0);
        let pixels = faces * w * h;
        if pixels > MAX_PIXELS as f64 {
            let attribute = if faces > 1.0 {
                "6 faces × width × height"
            } else {
                "width × height"
            };
            return Err(self.over(node, attribute, pixels, limit()));
        }
        Ok(())
    }
}
