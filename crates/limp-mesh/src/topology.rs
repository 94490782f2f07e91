//! Topology and simple geometry queries: edges with their faces, boundary loops, connected
//! components, Euler characteristic and genus, vertex one-rings, bounding box, diameter
//! estimate and mean edge length.

use crate::validate::ValidationOptions;
use crate::vector::{dot, sub};
use crate::{MeshError, Policy, TriMesh};

/// The unique undirected edges of a face list, with the faces around each.
///
/// The layout is that of `mesh_calculus::EdgeTopology`: `edges[e] = [a, b]` with `a < b`,
/// sorted; `face_edges[f][c]` is the edge opposite corner `c` of face `f`. Unlike it, an edge
/// may have any number of faces ([`MeshEdges::edge_faces`]), so non-manifold meshes can be
/// inspected too.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshEdges {
    /// Unique undirected edges `[a, b]`, `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// `face_edges[f][c]`: index of the edge opposite corner `c` of face `f`.
    pub face_edges: Vec<[u32; 3]>,
    /// `edge_faces(e)` is `face_list[face_offsets[e]..face_offsets[e + 1]]`.
    face_offsets: Vec<u32>,
    face_list: Vec<u32>,
}

impl MeshEdges {
    /// Builds the edges of a face list (`O(F log F)`).
    pub fn new(faces: &[[u32; 3]]) -> Self {
        // Each corner contributes the edge opposite it; sorting by (edge, face) groups the
        // faces of each edge in increasing order.
        let mut half_edges: Vec<(u64, u32)> = Vec::with_capacity(3 * faces.len());
        for (face, vertices) in faces.iter().enumerate() {
            for corner in 0..3 {
                let a = vertices[(corner + 1) % 3];
                let b = vertices[(corner + 2) % 3];
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                half_edges.push((key, (3 * face + corner) as u32));
            }
        }
        half_edges.sort_unstable();
        let mut edges = Vec::with_capacity(half_edges.len() / 2 + 1);
        let mut face_edges = vec![[0u32; 3]; faces.len()];
        let mut face_offsets = Vec::with_capacity(half_edges.len() / 2 + 2);
        let mut face_list = Vec::with_capacity(half_edges.len());
        for (slot, &(key, face_corner)) in half_edges.iter().enumerate() {
            if slot == 0 || half_edges[slot - 1].0 != key {
                face_offsets.push(face_list.len() as u32);
                edges.push([(key >> 32) as u32, key as u32]);
            }
            let (face, corner) = (face_corner as usize / 3, face_corner as usize % 3);
            face_edges[face][corner] = (edges.len() - 1) as u32;
            face_list.push(face as u32);
        }
        face_offsets.push(face_list.len() as u32);
        Self { edges, face_edges, face_offsets, face_list }
    }

    /// Number of unique edges `#E`.
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// The faces that contain edge `edge`, in increasing order (a face appears twice only
    /// when it repeats a vertex).
    pub fn edge_faces(&self, edge: usize) -> &[u32] {
        let start = self.face_offsets[edge] as usize;
        let end = self.face_offsets[edge + 1] as usize;
        &self.face_list[start..end]
    }

    /// Whether edge `edge` has exactly one face.
    pub fn is_boundary(&self, edge: usize) -> bool {
        self.edge_faces(edge).len() == 1
    }
}

/// Disjoint sets with path halving and union by size.
#[derive(Debug, Clone)]
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(count: usize) -> Self {
        Self { parent: (0..count as u32).collect(), size: vec![1; count] }
    }

    pub(crate) fn find(&mut self, mut item: usize) -> usize {
        while self.parent[item] as usize != item {
            let grandparent = self.parent[self.parent[item] as usize];
            self.parent[item] = grandparent;
            item = grandparent as usize;
        }
        item
    }

    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a as u32;
        self.size[a] += self.size[b];
    }
}

/// Connected components (through shared vertices of faces); an unreferenced vertex is a
/// component of its own.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Number of components.
    pub count: usize,
    /// Component of each vertex, numbered in order of first vertex.
    pub vertex_components: Vec<u32>,
    /// Component of each face.
    pub face_components: Vec<u32>,
}

/// Per-vertex lists of neighbouring vertices in compressed form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VertexNeighbors {
    offsets: Vec<usize>,
    neighbors: Vec<u32>,
}

impl VertexNeighbors {
    /// The neighbours of each of `num_vertices` vertices in the faces `faces` (vertices sharing
    /// an edge), sorted ascending: [`TriMesh::vertex_neighbors`] on plain slices.
    ///
    /// # Panics
    /// If a face names a vertex `≥ num_vertices` (validated meshes never do).
    pub fn from_faces(num_vertices: usize, faces: &[[u32; 3]]) -> Self {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(6 * faces.len());
        for &[a, b, c] in faces {
            for (from, to) in [(a, b), (b, a), (b, c), (c, b), (c, a), (a, c)] {
                if from != to {
                    pairs.push((from, to));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0usize; num_vertices + 1];
        for &(from, _) in &pairs {
            offsets[from as usize + 1] += 1;
        }
        for vertex in 0..num_vertices {
            offsets[vertex + 1] += offsets[vertex];
        }
        Self { offsets, neighbors: pairs.into_iter().map(|(_, to)| to).collect() }
    }

    /// The neighbours of vertex `vertex`.
    pub fn of(&self, vertex: usize) -> &[u32] {
        &self.neighbors[self.offsets[vertex]..self.offsets[vertex + 1]]
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All neighbour lists, one per vertex.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> {
        self.offsets.windows(2).map(|range| &self.neighbors[range[0]..range[1]])
    }
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingBox {
    /// Smallest coordinates.
    pub min: [f64; 3],
    /// Largest coordinates.
    pub max: [f64; 3],
}

impl BoundingBox {
    /// `max - min`.
    pub fn extent(&self) -> [f64; 3] {
        sub(self.max, self.min)
    }

    /// Length of the diagonal, an upper bound on the diameter of what it contains.
    pub fn diagonal_length(&self) -> f64 {
        let extent = self.extent();
        dot(extent, extent).sqrt()
    }

    /// The centre.
    pub fn center(&self) -> [f64; 3] {
        [0, 1, 2].map(|axis| 0.5 * (self.min[axis] + self.max[axis]))
    }
}

impl TriMesh {
    /// The unique edges with their faces (see [`MeshEdges`]).
    pub fn edges(&self) -> MeshEdges {
        MeshEdges::new(&self.faces)
    }

    /// Whether every edge has exactly two faces (a closed surface, if also manifold).
    pub fn is_closed(&self) -> bool {
        let edges = self.edges();
        !self.faces.is_empty()
            && (0..edges.num_edges()).all(|edge| edges.edge_faces(edge).len() == 2)
    }

    /// The boundary loops, each a cycle of vertices that follows the face orientation (the
    /// surface lies to the left), starting at its smallest vertex; loops are sorted by it.
    ///
    /// Errors when the boundary cannot be followed: a vertex where two boundary loops touch
    /// ([`MeshError::NonManifoldVertex`]) or a boundary that breaks off because neighbouring
    /// faces disagree in orientation ([`MeshError::InconsistentOrientation`]).
    pub fn boundary_loops(&self) -> Result<Vec<Vec<u32>>, MeshError> {
        let edges = self.edges();
        // Boundary half-edges (from, to, face), directed as their face traverses them.
        let mut boundary: Vec<(u32, u32, u32)> = Vec::new();
        for edge in 0..edges.num_edges() {
            if let &[face] = edges.edge_faces(edge) {
                let vertices = self.faces[face as usize];
                let corner = (0..3)
                    .find(|&c| edges.face_edges[face as usize][c] as usize == edge)
                    .unwrap_or(0);
                boundary.push((vertices[(corner + 1) % 3], vertices[(corner + 2) % 3], face));
            }
        }
        boundary.sort_unstable();
        if let Some(pair) = boundary.windows(2).find(|pair| pair[0].0 == pair[1].0) {
            return Err(MeshError::NonManifoldVertex { vertex: pair[0].0, fans: 2 });
        }
        let outgoing =
            |vertex: u32| boundary.binary_search_by_key(&vertex, |&(from, _, _)| from).ok();
        let mut visited = vec![false; boundary.len()];
        let mut loops = Vec::new();
        for start in 0..boundary.len() {
            if visited[start] {
                continue;
            }
            let mut cycle = Vec::new();
            let mut current = start;
            loop {
                visited[current] = true;
                let (from, to, face) = boundary[current];
                cycle.push(from);
                let Some(next) = outgoing(to) else {
                    // No boundary edge leaves `to`: the faces around it disagree in orientation.
                    let other = self.faces.iter().position(|f| {
                        f.contains(&to) && f.contains(&from) && *f != self.faces[face as usize]
                    });
                    return Err(MeshError::InconsistentOrientation {
                        edge: [from, to],
                        faces: [face as usize, other.unwrap_or(face as usize)],
                    });
                };
                if next == start {
                    break;
                }
                if visited[next] {
                    return Err(MeshError::NonManifoldVertex { vertex: to, fans: 2 });
                }
                current = next;
            }
            loops.push(cycle);
        }
        Ok(loops)
    }

    /// Connected components through the faces' vertices.
    pub fn connected_components(&self) -> Components {
        let mut sets = UnionFind::new(self.num_vertices());
        for &[a, b, c] in &self.faces {
            sets.union(a as usize, b as usize);
            sets.union(a as usize, c as usize);
        }
        let mut label = vec![u32::MAX; self.num_vertices()];
        let mut vertex_components = Vec::with_capacity(self.num_vertices());
        let mut count = 0;
        for vertex in 0..self.num_vertices() {
            let root = sets.find(vertex);
            if label[root] == u32::MAX {
                label[root] = count;
                count += 1;
            }
            vertex_components.push(label[root]);
        }
        let face_components =
            self.faces.iter().map(|face| vertex_components[face[0] as usize]).collect();
        Components { count: count as usize, vertex_components, face_components }
    }

    /// The Euler characteristic `χ = #V - #E + #F`, counting every vertex (an unreferenced
    /// vertex adds 1) and each unique edge once.
    pub fn euler_characteristic(&self) -> i64 {
        self.num_vertices() as i64 - self.edges().num_edges() as i64 + self.num_faces() as i64
    }

    /// The genus summed over components: for an orientable manifold with `c` components
    /// (unreferenced vertices not counted) and `b` boundary loops, `χ = 2c - 2g - b`.
    ///
    /// Errors unless the mesh has no repeated vertex in a face, manifold edges and vertices
    /// and a consistent orientation (the formula does not hold otherwise). Unused vertices and
    /// zero-area faces are allowed.
    pub fn genus(&self) -> Result<usize, MeshError> {
        let options = ValidationOptions {
            zero_area_faces: Policy::Allow,
            unreferenced_vertices: Policy::Allow,
            ..ValidationOptions::strict()
        };
        self.validate_with(&options)?;
        let components = self.connected_components();
        let mut used = vec![false; self.num_vertices()];
        for &vertex in self.faces.iter().flatten() {
            used[vertex as usize] = true;
        }
        let mut component_has_face = vec![false; components.count];
        for &component in &components.face_components {
            component_has_face[component as usize] = true;
        }
        let surfaces = component_has_face.iter().filter(|&&has| has).count() as i64;
        let used_vertices = used.iter().filter(|&&is_used| is_used).count() as i64;
        let chi = used_vertices - self.edges().num_edges() as i64 + self.num_faces() as i64;
        let boundaries = self.boundary_loops()?.len() as i64;
        let twice_genus = 2 * surfaces - chi - boundaries;
        // For a valid orientable manifold this is even and non-negative by the classification
        // of surfaces; anything else would be a bug in the checks above.
        assert!(
            twice_genus >= 0 && twice_genus % 2 == 0,
            "2g = {twice_genus} for a validated mesh"
        );
        Ok((twice_genus / 2) as usize)
    }

    /// The neighbours of each vertex (vertices sharing an edge with it), sorted ascending.
    /// Works for any mesh.
    pub fn vertex_neighbors(&self) -> VertexNeighbors {
        VertexNeighbors::from_faces(self.num_vertices(), &self.faces)
    }

    /// The one-ring of each vertex in counter-clockwise order seen from outside (the order
    /// of the face orientation). An interior vertex with `k` faces has `k` neighbours,
    /// starting at its smallest one; a boundary vertex has `k + 1`, starting at the neighbour
    /// across the boundary edge that leaves it. Unreferenced vertices have an empty ring.
    ///
    /// Errors with [`MeshError::NonManifoldVertex`] when a vertex's faces do not form a single
    /// consistently oriented fan.
    pub fn vertex_one_rings(&self) -> Result<VertexNeighbors, MeshError> {
        // Corners grouped by vertex: (vertex, next, previous) for each face corner, in the
        // face's counter-clockwise order next → previous.
        let mut corners: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * self.faces.len());
        for face in &self.faces {
            for corner in 0..3 {
                corners.push((face[corner], face[(corner + 1) % 3], face[(corner + 2) % 3]));
            }
        }
        corners.sort_unstable();
        let mut offsets = vec![0usize; self.num_vertices() + 1];
        let mut neighbors = Vec::with_capacity(corners.len() + self.num_vertices());
        let mut start = 0;
        for vertex in 0..self.num_vertices() as u32 {
            let end = start + corners[start..].iter().take_while(|&&(v, _, _)| v == vertex).count();
            let fan = &corners[start..end];
            if !fan.is_empty() {
                ordered_fan(vertex, fan, &mut neighbors)?;
            }
            offsets[vertex as usize + 1] = neighbors.len();
            start = end;
        }
        Ok(VertexNeighbors { offsets, neighbors })
    }

    /// The smallest box containing all vertices; `None` without vertices.
    pub fn bounding_box(&self) -> Option<BoundingBox> {
        let first = *self.positions.first()?;
        let mut bounds = BoundingBox { min: first, max: first };
        for position in &self.positions {
            for axis in 0..3 {
                bounds.min[axis] = bounds.min[axis].min(position[axis]);
                bounds.max[axis] = bounds.max[axis].max(position[axis]);
            }
        }
        Some(bounds)
    }

    /// An estimate of the Euclidean diameter (largest distance between two vertices) by
    /// repeated farthest-point sweeps, in `O(#V)`; `None` without vertices.
    ///
    /// It is the distance of two actual vertices, so never above the diameter, and at least
    /// half of it (the farthest vertex from any vertex is at least half the diameter away);
    /// on round shapes it is usually exact. [`BoundingBox::diagonal_length`] bounds it from
    /// above.
    pub fn diameter_estimate(&self) -> Option<f64> {
        const SWEEPS: usize = 4;
        let farthest_from = |origin: [f64; 3]| {
            let mut best = (0, 0.0);
            for (vertex, &position) in self.positions.iter().enumerate() {
                let offset = sub(position, origin);
                let squared = dot(offset, offset);
                if squared > best.1 {
                    best = (vertex, squared);
                }
            }
            best
        };
        let mut current = *self.positions.first()?;
        let mut best_squared: f64 = 0.0;
        for _ in 0..SWEEPS {
            let (vertex, squared) = farthest_from(current);
            if squared <= best_squared && best_squared > 0.0 {
                break;
            }
            best_squared = best_squared.max(squared);
            current = self.positions[vertex];
        }
        Some(best_squared.sqrt())
    }

    /// The mean length of the unique edges (each shared edge counted once), the `h` of the
    /// heat method's time step; `None` without faces.
    pub fn mean_edge_length(&self) -> Option<f64> {
        let edges = self.edges();
        if edges.num_edges() == 0 {
            return None;
        }
        let total: f64 = edges
            .edges
            .iter()
            .map(|&[a, b]| {
                let offset = sub(self.positions[a as usize], self.positions[b as usize]);
                dot(offset, offset).sqrt()
            })
            .sum();
        Some(total / edges.num_edges() as f64)
    }
}

/// Appends the neighbours of `vertex` in fan order, given its corners `(vertex, next, prev)`.
fn ordered_fan(
    vertex: u32,
    fan: &[(u32, u32, u32)],
    neighbors: &mut Vec<u32>,
) -> Result<(), MeshError> {
    let non_manifold = || MeshError::NonManifoldVertex { vertex, fans: 2 };
    // Each face maps its `next` neighbour to its `previous` one; a manifold, consistently
    // oriented fan is a single chain (open at a boundary) or a single cycle.
    let step = |from: u32| -> Result<Option<u32>, MeshError> {
        let mut found = fan.iter().filter(|&&(_, next, _)| next == from);
        let first = found.next().map(|&(_, _, previous)| previous);
        if found.next().is_some() { Err(non_manifold()) } else { Ok(first) }
    };
    let starts: Vec<u32> = fan
        .iter()
        .map(|&(_, next, _)| next)
        .filter(|&next| !fan.iter().any(|&(_, _, previous)| previous == next))
        .collect();
    let start = match starts.as_slice() {
        [] => fan.iter().map(|&(_, next, _)| next).min().unwrap_or(vertex),
        [start] => *start,
        _ => return Err(non_manifold()),
    };
    let first_len = neighbors.len();
    neighbors.push(start);
    let mut current = start;
    for _ in 0..fan.len() {
        match step(current)? {
            Some(next) if next == start => break,
            Some(next) => {
                neighbors.push(next);
                current = next;
            }
            None => return Err(non_manifold()),
        }
    }
    // A single fan visits one neighbour per face (plus one when open): anything less means
    // several fans share this vertex.
    let expected = if starts.is_empty() { fan.len() } else { fan.len() + 1 };
    if neighbors.len() - first_len != expected {
        return Err(non_manifold());
    }
    Ok(())
}
