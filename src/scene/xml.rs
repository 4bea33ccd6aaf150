//! A small mutable XML tree: a robot file read with roxmltree, edited in memory (floatsim never
//! edits a user's file on disk) and written back for MuJoCo. Comments and processing
//! instructions are dropped; text and attributes are kept and escaped.

use std::fmt::Write as _;

/// An element.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Tag name.
    pub name: String,
    /// Attributes in document order.
    pub attributes: Vec<(String, String)>,
    /// Children in document order.
    pub children: Vec<Node>,
    /// Line of the element in its file (0 for elements floatsim adds).
    pub line: u32,
}

/// A child of an element.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// An element.
    Element(Element),
    /// Text.
    Text(String),
}

impl Element {
    /// A new element without children.
    pub fn new(name: &str, attributes: &[(&str, String)]) -> Self {
        Element {
            name: name.into(),
            attributes: attributes
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
            children: Vec::new(),
            line: 0,
        }
    }

    /// The document's root, from `text`.
    pub fn parse(text: &str) -> Result<Self, String> {
        // The text was read within its size budget (16 MB), which bounds the tree too.
        let doc = roxmltree::Document::parse(text).map_err(|e| e.to_string())?;
        Ok(Self::from_node(&doc, doc.root_element()))
    }

    fn from_node(doc: &roxmltree::Document, n: roxmltree::Node) -> Self {
        let mut children = Vec::new();
        for c in n.children() {
            if c.is_element() {
                children.push(Node::Element(Self::from_node(doc, c)));
            } else if c.is_text() {
                let t = c.text().unwrap_or("");
                if !t.trim().is_empty() {
                    children.push(Node::Text(t.to_string()));
                }
            }
        }
        Element {
            name: n.tag_name().name().to_string(),
            attributes: n
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
            children,
            line: doc.text_pos_at(n.range().start).row,
        }
    }

    /// The value of attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Sets attribute `key` to `value`: in its place if the element has it, else at the end.
    pub fn set_attr(&mut self, key: &str, value: String) {
        match self.attributes.iter_mut().find(|(k, _)| k == key) {
            Some((_, v)) => *v = value,
            None => self.attributes.push((key.into(), value)),
        }
    }

    /// Calls `f` on every element of the subtree (this one first), depth first.
    pub fn visit_mut(&mut self, f: &mut impl FnMut(&mut Element)) {
        f(self);
        for e in self.elements_mut() {
            e.visit_mut(f);
        }
    }

    /// The element children.
    pub fn elements(&self) -> impl Iterator<Item = &Element> {
        self.children.iter().filter_map(|c| match c {
            Node::Element(e) => Some(e),
            Node::Text(_) => None,
        })
    }

    /// The element children, mutable.
    pub fn elements_mut(&mut self) -> impl Iterator<Item = &mut Element> {
        self.children.iter_mut().filter_map(|c| match c {
            Node::Element(e) => Some(e),
            Node::Text(_) => None,
        })
    }

    /// The first child element named `name`, created at the end if there is none.
    pub fn child_or_insert(&mut self, name: &str) -> &mut Element {
        let at = self
            .children
            .iter()
            .position(|c| matches!(c, Node::Element(e) if e.name == name));
        let at = match at {
            Some(i) => i,
            None => {
                self.children.push(Node::Element(Element::new(name, &[])));
                self.children.len() - 1
            }
        };
        match &mut self.children[at] {
            Node::Element(e) => e,
            Node::Text(_) => unreachable!("the index is an element's"),
        }
    }

    /// Removes the child elements for which `drop` is true, returning them.
    pub fn remove_children(&mut self, drop: impl Fn(&Element) -> bool) -> Vec<Element> {
        let mut removed = Vec::new();
        let mut kept = Vec::new();
        for c in std::mem::take(&mut self.children) {
            match c {
                Node::Element(e) if drop(&e) => removed.push(e),
                other => kept.push(other),
            }
        }
        self.children = kept;
        removed
    }

    /// Every element of the subtree (this one first), depth first.
    pub fn descendants(&self) -> Vec<&Element> {
        let mut out = vec![self];
        for e in self.elements() {
            out.extend(e.descendants());
        }
        out
    }

    /// The element of the subtree named `name` with attribute `name` = `value`, mutable.
    pub fn find_mut(&mut self, tag: &str, value: &str) -> Option<&mut Element> {
        if self.name == tag && self.attr("name") == Some(value) {
            return Some(self);
        }
        self.elements_mut().find_map(|e| e.find_mut(tag, value))
    }

    /// The XML text.
    pub fn write(&self) -> String {
        let mut out = String::new();
        self.write_into(&mut out, 0);
        out
    }

    fn write_into(&self, out: &mut String, depth: usize) {
        let pad = "  ".repeat(depth);
        let _ = write!(out, "{pad}<{}", self.name);
        for (k, v) in &self.attributes {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for c in &self.children {
            match c {
                Node::Element(e) => e.write_into(out, depth + 1),
                Node::Text(t) => {
                    let _ = writeln!(out, "{pad}  {}", escape(t.trim()));
                }
            }
        }
        let _ = writeln!(out, "{pad}</{}>", self.name);
    }
}

/// `v` as floatsim writes numbers into a scene: at most 9 decimals, no trailing zeros.
pub fn num(v: f64) -> String {
    format!("{v:.9}")
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

/// [`num`] of each, separated by spaces.
pub fn nums(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_document_survives_a_round_trip_without_its_comments() {
        let text = "<mujoco model=\"a &amp; b\"><!-- c --><worldbody><body name=\"x\" pos=\"0 0 1\"><geom size=\"1\"/></body></worldbody></mujoco>";
        let root = Element::parse(text).unwrap();
        let again = Element::parse(&root.write()).unwrap();
        assert_eq!(strip_lines(&root), strip_lines(&again), "{}", root.write());
        assert_eq!(root.attr("model"), Some("a & b"));
        assert!(!root.write().contains("<!--"));
    }

    fn strip_lines(e: &Element) -> Element {
        let mut e = e.clone();
        e.line = 0;
        e.children = e
            .children
            .into_iter()
            .map(|c| match c {
                Node::Element(x) => Node::Element(strip_lines(&x)),
                t => t,
            })
            .collect();
        e
    }
}
