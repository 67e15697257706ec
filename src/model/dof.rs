//! Typed degrees of freedom. All index arithmetic for the global vectors lives here.

use std::fmt;

/// Direction of a degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dir {
    /// Vertical translation.
    Y,
    /// Horizontal translation.
    Z,
    /// Cross-section rotation in the x–y plane (≈ dy/dx).
    ThetaY,
    /// Cross-section rotation in the x–z plane (≈ dz/dx).
    ThetaZ,
}

impl fmt::Display for Dir {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Dir::Y => "y",
            Dir::Z => "z",
            Dir::ThetaY => "θy",
            Dir::ThetaZ => "θz",
        })
    }
}

/// A physical point that carries DOFs: a shaft node or a pedestal (0-based indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Point {
    /// Shaft node (0-based).
    Node(usize),
    /// Pedestal (0-based, in file order).
    Pedestal(usize),
}

/// One degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Dof {
    /// Where.
    pub point: Point,
    /// Which direction.
    pub dir: Dir,
}

/// Map between typed DOFs and global indices.
///
/// Order: shaft nodes in axial order, 4 DOF each `[y, z, θy, θz]`; a pedestal's `[y, z]`
/// follow directly after the journal node of the first bearing on it (this keeps the
/// matrices banded), pedestals without a bearing go last.
#[derive(Debug, Clone)]
pub struct DofMap {
    node_base: Vec<usize>,
    pedestal_base: Vec<usize>,
    labels: Vec<String>,
    pedestal_names: Vec<String>,
    n: usize,
}

impl DofMap {
    /// Build the map. `pedestal_after[p]` is the journal node a pedestal follows, if any.
    pub(crate) fn new(
        n_nodes: usize,
        pedestal_after: &[Option<usize>],
        node_labels: Vec<String>,
        pedestal_names: Vec<String>,
    ) -> Self {
        let mut node_base = vec![0; n_nodes];
        let mut pedestal_base = vec![usize::MAX; pedestal_after.len()];
        let mut next = 0;
        for (node, base) in node_base.iter_mut().enumerate() {
            *base = next;
            next += 4;
            for (p, after) in pedestal_after.iter().enumerate() {
                if *after == Some(node) {
                    pedestal_base[p] = next;
                    next += 2;
                }
            }
        }
        for b in pedestal_base.iter_mut().filter(|b| **b == usize::MAX) {
            *b = next;
            next += 2;
        }
        Self {
            node_base,
            pedestal_base,
            labels: node_labels,
            pedestal_names,
            n: next,
        }
    }

    /// Total number of DOFs.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no DOFs (never for a valid model).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Number of shaft nodes.
    pub fn n_nodes(&self) -> usize {
        self.node_base.len()
    }

    /// Global index of a DOF. Panics on a pedestal rotation (pedestals have none): a programmer error.
    pub fn index(&self, dof: Dof) -> usize {
        match dof.point {
            Point::Node(n) => {
                self.node_base[n]
                    + match dof.dir {
                        Dir::Y => 0,
                        Dir::Z => 1,
                        Dir::ThetaY => 2,
                        Dir::ThetaZ => 3,
                    }
            }
            Point::Pedestal(p) => {
                self.pedestal_base[p]
                    + match dof.dir {
                        Dir::Y => 0,
                        Dir::Z => 1,
                        Dir::ThetaY | Dir::ThetaZ => panic!("pedestals have no rotational DOF"),
                    }
            }
        }
    }

    /// Index of a shaft-node DOF.
    pub fn node(&self, node: usize, dir: Dir) -> usize {
        self.index(Dof {
            point: Point::Node(node),
            dir,
        })
    }

    /// Index of a pedestal DOF (`Y` or `Z`).
    pub fn pedestal(&self, pedestal: usize, dir: Dir) -> usize {
        self.index(Dof {
            point: Point::Pedestal(pedestal),
            dir,
        })
    }

    /// The typed DOF at a global index.
    pub fn dof(&self, index: usize) -> Option<Dof> {
        for (n, &b) in self.node_base.iter().enumerate() {
            if (b..b + 4).contains(&index) {
                let dir = [Dir::Y, Dir::Z, Dir::ThetaY, Dir::ThetaZ][index - b];
                return Some(Dof {
                    point: Point::Node(n),
                    dir,
                });
            }
        }
        for (p, &b) in self.pedestal_base.iter().enumerate() {
            if (b..b + 2).contains(&index) {
                let dir = [Dir::Y, Dir::Z][index - b];
                return Some(Dof {
                    point: Point::Pedestal(p),
                    dir,
                });
            }
        }
        None
    }

    /// Human description, e.g. `node 6 (left bearing journal), y`.
    pub fn describe(&self, index: usize) -> String {
        match self.dof(index) {
            Some(Dof {
                point: Point::Node(n),
                dir,
            }) => {
                let label = self.labels.get(n).map(String::as_str).unwrap_or("");
                if label.is_empty() {
                    format!("node {}, {dir}", n + 1)
                } else {
                    format!("node {} ({label}), {dir}", n + 1)
                }
            }
            Some(Dof {
                point: Point::Pedestal(p),
                dir,
            }) => format!(
                "pedestal `{}`, {dir}",
                self.pedestal_names
                    .get(p)
                    .map(String::as_str)
                    .unwrap_or("?")
            ),
            None => format!("index {index} (out of range)"),
        }
    }
}
