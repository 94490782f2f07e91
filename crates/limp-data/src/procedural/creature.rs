//! The procedural creature: a quadruped skeleton of round-cone bones (a two-segment torso, neck,
//! head, a two-segment tail, four two-segment legs), its style (non-isometric proportions) and pose
//! (joint rotations) parameters, and linear-blend skinning of the template by both.

use super::linear::{
    Matrix, Vector, add, apply, frame_along, multiply, norm, rotation, scale, sub, transpose,
};
use super::sdf::RoundCone;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One bone of the rest skeleton.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bone {
    pub(crate) name: &'static str,
    /// Index of the parent bone; the root (torso) is its own parent.
    pub(crate) parent: usize,
    pub(crate) cone: RoundCone,
    /// Which style proportions scale this bone's length and girth.
    pub(crate) length_group: LengthGroup,
}

/// Bones scaled together by one style proportion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LengthGroup {
    Torso,
    Neck,
    Head,
    Tail,
    FrontLeg,
    HindLeg,
}

/// Number of bones of the creature.
pub const NUM_BONES: usize = 14;

/// Names of the bones, in index order (pose rotations are indexed the same way).
pub const BONE_NAMES: [&str; NUM_BONES] = [
    "torso",
    "chest",
    "neck",
    "head",
    "tail_base",
    "tail_tip",
    "front_left_thigh",
    "front_left_shin",
    "front_right_thigh",
    "front_right_shin",
    "hind_left_thigh",
    "hind_left_shin",
    "hind_right_thigh",
    "hind_right_shin",
];

/// Lateral offset of the hips from the spine (template units).
const HIP_OFFSET: f64 = 0.32;
/// Radius of the thighs at the hip (template units), their widest point.
const THIGH_RADIUS: f64 = 0.19;

/// The rest skeleton (neutral style, rest pose), in creature units (body length ≈ 3.2, feet at
/// z ≈ −1.3, x forward, z up).
pub(crate) fn rest_skeleton() -> Vec<Bone> {
    let cone =
        |a: Vector, b: Vector, radius_a: f64, radius_b: f64| RoundCone { a, b, radius_a, radius_b };
    // The spine bends at the middle of the torso: the hind half is the root, the chest (front
    // half, carrying the neck and the front legs) turns about the joint at x = 0. The two
    // halves are one round cone split in two, so the rest surface is the single cone's.
    let mut bones = vec![
        Bone {
            name: BONE_NAMES[0],
            parent: 0,
            cone: cone([-0.75, 0.0, 0.0], [0.0, 0.0, 0.0], 0.40, 0.42),
            length_group: LengthGroup::Torso,
        },
        Bone {
            name: BONE_NAMES[1],
            parent: 0,
            cone: cone([0.0, 0.0, 0.0], [0.75, 0.0, 0.0], 0.42, 0.44),
            length_group: LengthGroup::Torso,
        },
        Bone {
            name: BONE_NAMES[2],
            parent: 1,
            cone: cone([0.70, 0.0, 0.15], [1.05, 0.0, 0.55], 0.25, 0.21),
            length_group: LengthGroup::Neck,
        },
        Bone {
            name: BONE_NAMES[3],
            parent: 2,
            cone: cone([1.05, 0.0, 0.60], [1.50, 0.0, 0.48], 0.27, 0.17),
            length_group: LengthGroup::Head,
        },
        Bone {
            name: BONE_NAMES[4],
            parent: 0,
            cone: cone([-0.72, 0.0, 0.10], [-1.15, 0.0, 0.35], 0.18, 0.16),
            length_group: LengthGroup::Tail,
        },
        Bone {
            name: BONE_NAMES[5],
            parent: 4,
            cone: cone([-1.15, 0.0, 0.35], [-1.55, 0.0, 0.48], 0.16, 0.13),
            length_group: LengthGroup::Tail,
        },
    ];
    for (front, x) in [(true, 0.52), (false, -0.52)] {
        for y in [HIP_OFFSET, -HIP_OFFSET] {
            let group = if front { LengthGroup::FrontLeg } else { LengthGroup::HindLeg };
            let thigh = bones.len();
            bones.push(Bone {
                name: BONE_NAMES[thigh],
                parent: if front { 1 } else { 0 },
                cone: cone([x, y, -0.10], [x, y, -0.65], THIGH_RADIUS, 0.155),
                length_group: group,
            });
            bones.push(Bone {
                name: BONE_NAMES[thigh + 1],
                parent: thigh,
                cone: cone([x, y, -0.65], [x, y, -1.15], 0.155, 0.135),
                length_group: group,
            });
        }
    }
    bones
}

/// Non-isometric proportions of the creature: each a scale factor, 1 = the template.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StyleParameters {
    /// Torso length (along the spine).
    pub torso_length: f64,
    /// Torso girth (across the spine).
    pub torso_girth: f64,
    /// Neck length.
    pub neck_length: f64,
    /// Head size (length and girth together).
    pub head_size: f64,
    /// Tail length (both segments).
    pub tail_length: f64,
    /// Front-leg length (both segments).
    pub front_leg_length: f64,
    /// Hind-leg length (both segments).
    pub hind_leg_length: f64,
    /// Girth of all four legs.
    pub leg_girth: f64,
    /// Girth of the neck and tail.
    pub neck_tail_girth: f64,
}

impl StyleParameters {
    /// The template's own proportions (every factor 1).
    pub const NEUTRAL: Self = Self {
        torso_length: 1.0,
        torso_girth: 1.0,
        neck_length: 1.0,
        head_size: 1.0,
        tail_length: 1.0,
        front_leg_length: 1.0,
        hind_leg_length: 1.0,
        leg_girth: 1.0,
        neck_tail_girth: 1.0,
    };

    /// Each factor uniform in `[low, high]`.
    pub fn random(rng: &mut impl Rng, low: f64, high: f64) -> Self {
        let mut draw = || rng.gen_range(low..=high);
        let mut style = Self {
            torso_length: draw(),
            torso_girth: draw(),
            neck_length: draw(),
            head_size: draw(),
            tail_length: draw(),
            front_leg_length: draw(),
            hind_leg_length: draw(),
            leg_girth: draw(),
            neck_tail_girth: draw(),
        };
        style.leg_girth = style.leg_girth.min(style.max_leg_girth());
        style
    }

    /// The largest leg girth that keeps a gap between the left and right thighs: the hips sit
    /// at `±HIP_OFFSET · torso_girth` and the thighs have radius `THIGH_RADIUS · leg_girth`.
    pub fn max_leg_girth(&self) -> f64 {
        // Leave a gap of 0.04 units (about half a template edge) between the thighs.
        (2.0 * HIP_OFFSET * self.torso_girth - 0.04) / (2.0 * THIGH_RADIUS)
    }

    fn factors(&self) -> [f64; 9] {
        [
            self.torso_length,
            self.torso_girth,
            self.neck_length,
            self.head_size,
            self.tail_length,
            self.front_leg_length,
            self.hind_leg_length,
            self.leg_girth,
            self.neck_tail_girth,
        ]
    }

    /// `(length, girth)` scale of a bone.
    fn bone_scales(&self, group: LengthGroup) -> (f64, f64) {
        match group {
            LengthGroup::Torso => (self.torso_length, self.torso_girth),
            LengthGroup::Neck => (self.neck_length, self.neck_tail_girth),
            LengthGroup::Head => (self.head_size, self.head_size),
            LengthGroup::Tail => (self.tail_length, self.neck_tail_girth),
            LengthGroup::FrontLeg => (self.front_leg_length, self.leg_girth),
            LengthGroup::HindLeg => (self.hind_leg_length, self.leg_girth),
        }
    }

    /// Whether every factor is finite and positive.
    pub fn is_valid(&self) -> bool {
        self.factors().iter().all(|f| f.is_finite() && *f > 0.0)
    }
}

/// Joint rotations: one rotation vector (axis × angle in radians, in world axes of the rest
/// pose) per bone, about the bone's proximal joint, composed down the hierarchy. The root's
/// entry rotates the whole creature about the torso's centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseParameters {
    /// `rotations[b]` for bone `b` of [`BONE_NAMES`].
    pub rotations: Vec<[f64; 3]>,
}

impl PoseParameters {
    /// The rest pose: every rotation zero.
    pub fn rest() -> Self {
        Self { rotations: vec![[0.0; 3]; NUM_BONES] }
    }

    /// A random articulation: the spine bends (the chest turns about the middle of the torso),
    /// neck, head and tail swing in pitch and yaw, hips swing forward and back with some
    /// abduction, knees bend one way. `amplitude` scales every range (1 = the default ranges:
    /// spine ±37° in pitch and ±46° in yaw, neck ±57°, head ±40°, each tail segment ±57° in
    /// pitch and ±69° in yaw, hip swing ±52° with 0–14° outward abduction, knee 0–80°); the
    /// hind half of the torso stays put. The draw is not checked for collisions between bones;
    /// [`crate::ProceduralOptions::pose`] draws until one keeps them apart. At amplitude 1
    /// two poses of one style then differ by about 9 % of the diameter (mean point distance
    /// after rigid alignment, [`crate::variation`]), as FAUST's poses do (9.3 %).
    pub fn random(rng: &mut impl Rng, amplitude: f64) -> Self {
        let mut angle = |low: f64, high: f64| amplitude * rng.gen_range(low..=high);
        let mut rotations = vec![[0.0; 3]; NUM_BONES];
        // Pitch is a rotation about y (nose up for negative), yaw about z.
        rotations[1] = [0.0, angle(-0.33, 0.33), angle(-0.4, 0.4)];
        rotations[2] = [0.0, angle(-1.0, 1.0), angle(-1.0, 1.0)];
        rotations[3] = [0.0, angle(-0.7, 0.7), angle(-0.7, 0.7)];
        rotations[4] = [0.0, angle(-1.0, 1.0), angle(-1.2, 1.2)];
        rotations[5] = [0.0, angle(-1.0, 1.0), angle(-1.2, 1.2)];
        for leg in 0..4 {
            let thigh = 6 + 2 * leg;
            let front = leg < 2;
            let left = leg % 2 == 0;
            let swing = angle(-0.9, 0.9);
            // Abduction moves the foot outward only, so left and right legs never meet.
            let abduction = angle(0.0, 0.25) * if left { -1.0 } else { 1.0 };
            rotations[thigh] = [abduction, swing, 0.0];
            // Front knees fold the foot forward and hind knees backward, keeping the feet of
            // one side apart when the legs swing toward each other.
            let bend = angle(0.0, 1.4);
            rotations[thigh + 1] = [0.0, if front { -bend } else { bend }, 0.0];
        }
        Self { rotations }
    }

    /// Whether there is one finite rotation per bone.
    pub fn is_valid(&self) -> bool {
        self.rotations.len() == NUM_BONES && self.rotations.iter().flatten().all(|v| v.is_finite())
    }
}

/// An affine map `x ↦ linear · x + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Affine {
    pub(crate) linear: Matrix,
    pub(crate) translation: Vector,
}

impl Affine {
    pub(crate) fn apply(&self, x: Vector) -> Vector {
        add(apply(&self.linear, x), self.translation)
    }

    /// `self ∘ other`.
    fn then_after(&self, other: &Affine) -> Affine {
        Affine {
            linear: multiply(&self.linear, &other.linear),
            translation: self.apply(other.translation),
        }
    }
}

/// The per-bone affine map taking template points to the styled and posed creature.
///
/// Style: bone `b` scales by `length` along its axis and `girth` across it, about its proximal
/// joint (the root about its midpoint), and that joint follows the parent's styled map. Pose:
/// bone `b` rotates about its styled joint, composed with its parent's rotation.
pub(crate) fn bone_transforms(
    bones: &[Bone],
    style: &StyleParameters,
    pose: &PoseParameters,
) -> Vec<Affine> {
    let mut styled: Vec<Affine> = Vec::with_capacity(bones.len());
    let mut posed: Vec<Affine> = Vec::with_capacity(bones.len());
    for (index, bone) in bones.iter().enumerate() {
        let is_root = index == bone.parent;
        assert!(is_root || bone.parent < index, "parents come before their children");
        // === Style: scale in the bone's frame about its anchor
        let anchor = if is_root { scale(add(bone.cone.a, bone.cone.b), 0.5) } else { bone.cone.a };
        let (length, girth) = style.bone_scales(bone.length_group);
        let frame = frame_along(sub(bone.cone.b, bone.cone.a));
        let diagonal = [[girth, 0.0, 0.0], [0.0, girth, 0.0], [0.0, 0.0, length]];
        let linear = multiply(&frame, &multiply(&diagonal, &transpose(&frame)));
        let moved_anchor = if is_root { anchor } else { styled[bone.parent].apply(anchor) };
        let style_map = Affine { linear, translation: sub(moved_anchor, apply(&linear, anchor)) };
        // === Pose: rotate about the styled joint, after the parent's motion
        let local = rotation(pose.rotations[index]);
        let pose_map = if is_root {
            Affine { linear: local, translation: sub(moved_anchor, apply(&local, moved_anchor)) }
        } else {
            let parent = posed[bone.parent];
            let joint = parent.apply(moved_anchor);
            let world = multiply(&parent.linear, &local);
            Affine { linear: world, translation: sub(joint, apply(&world, moved_anchor)) }
        };
        styled.push(style_map);
        posed.push(pose_map);
    }
    posed.iter().zip(&styled).map(|(pose_map, style_map)| pose_map.then_after(style_map)).collect()
}

/// Gap that bones apart in the rest pose must keep in every pose (template units, about a
/// quarter of a template edge at 1 000 vertices).
pub(crate) const COLLISION_MARGIN: f64 = 0.03;
/// Bones closer than this in the rest pose are neighbours about a joint (a knee under the
/// belly, a neck over a shoulder) and are not checked against each other; the two halves of
/// the torso count as one bone for this.
const REST_NEIGHBOURS: f64 = 0.15;

/// Spheres along each bone's axis for one pose (radii interpolated between the cone's ends,
/// girths multiplied by `girth_margin`): they bound the round cone from inside to within a few
/// percent of its radius.
const SPHERES: usize = 8;
type BoneSpheres = [(Vector, f64); SPHERES];

fn bone_spheres(
    bones: &[Bone],
    style: &StyleParameters,
    pose: &PoseParameters,
    girth_margin: f64,
) -> Vec<BoneSpheres> {
    let transforms = bone_transforms(bones, style, pose);
    bones
        .iter()
        .zip(&transforms)
        .map(|(bone, map)| {
            let girth = style.bone_scales(bone.length_group).1 * girth_margin;
            let cone = &bone.cone;
            std::array::from_fn(|k| {
                let t = k as f64 / (SPHERES - 1) as f64;
                let centre = add(scale(cone.a, 1.0 - t), scale(cone.b, t));
                let radius = (cone.radius_a * (1.0 - t) + cone.radius_b * t) * girth;
                (map.apply(centre), radius)
            })
        })
        .collect()
}

/// The gap between bones `i` and `j` (negative where they overlap).
fn bone_gap(spheres: &[BoneSpheres], i: usize, j: usize) -> f64 {
    let mut best = f64::INFINITY;
    for &(p, r) in &spheres[i] {
        for &(q, s) in &spheres[j] {
            best = best.min(norm(sub(p, q)) - r - s);
        }
    }
    best
}

/// The collision check of poses for one skeleton and style: which pairs of bones are
/// [`REST_NEIGHBOURS`] apart in the rest pose (computed once), and which of them a pose brings
/// within [`COLLISION_MARGIN`] of each other.
#[derive(Debug)]
pub(crate) struct CollisionCheck<'a> {
    bones: &'a [Bone],
    style: StyleParameters,
    girth_margin: f64,
    /// The pairs `(b, c)`, `b < c`, apart in the rest pose.
    apart_at_rest: Vec<(usize, usize)>,
}

impl<'a> CollisionCheck<'a> {
    /// The check for proportions `style` with every girth multiplied by `girth_margin`.
    pub(crate) fn new(bones: &'a [Bone], style: &StyleParameters, girth_margin: f64) -> Self {
        let rest = bone_spheres(bones, style, &PoseParameters::rest(), girth_margin);
        // The torso's halves are one body: a neighbour of either is a neighbour of both.
        let body = |b: usize| if b <= 1 { [0, 1] } else { [b, b] };
        let apart_at_rest = (0..bones.len())
            .flat_map(|i| (i + 1..bones.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                body(i)
                    .iter()
                    .all(|&i| body(j).iter().all(|&j| bone_gap(&rest, i, j) > REST_NEIGHBOURS))
            })
            .collect();
        Self { bones, style: *style, girth_margin, apart_at_rest }
    }

    /// The pairs apart at rest that `pose` brings within [`COLLISION_MARGIN`]; empty when every
    /// such pair keeps its gap.
    pub(crate) fn colliding(&self, pose: &PoseParameters) -> Vec<(usize, usize)> {
        let posed = bone_spheres(self.bones, &self.style, pose, self.girth_margin);
        self.apart_at_rest
            .iter()
            .copied()
            .filter(|&(i, j)| bone_gap(&posed, i, j) <= COLLISION_MARGIN)
            .collect()
    }
}

/// Half-length of the spine's bend zone (template units): the torso's skinning weight passes
/// from its hind half to the chest over `x ∈ [−SPINE_BLEND, SPINE_BLEND]` of the rest pose.
const SPINE_BLEND: f64 = 0.4;

/// Divides every weight by their sum.
pub(crate) fn normalize(weights: &mut [(u32, f64)]) {
    let total: f64 = weights.iter().map(|w| w.1).sum();
    for weight in weights {
        weight.1 /= total;
    }
}

/// Skinning weights of a point: bones whose surfaces are within a few `blend_width` of the
/// nearest bone surface share it, with weights `exp(−(gap / blend_width)²)` normalized to sum 1.
/// The two torso halves count as one bone there (their surfaces meet along a seam, where a
/// distance-based blend would crease the bend); the torso's weight is then split between them
/// by a smoothstep along the spine over `±SPINE_BLEND`, a bend as wide as the torso is thick.
pub(crate) fn skinning_weights(bones: &[Bone], point: Vector, blend_width: f64) -> Vec<(u32, f64)> {
    let mut distances: Vec<f64> = bones.iter().map(|bone| bone.cone.distance(point)).collect();
    // Index 0 stands for the whole torso until the split below; the chest's own entry goes.
    distances[0] = distances[0].min(distances[1]);
    distances[1] = f64::INFINITY;
    let nearest = distances.iter().copied().fold(f64::INFINITY, f64::min);
    // Weights below this are dropped: their influence is under a thousandth of the nearest
    // bone's, well below the triangle size at any template resolution.
    let cutoff = 1e-3;
    let mut weights: Vec<(u32, f64)> = distances
        .iter()
        .enumerate()
        .map(|(bone, &distance)| {
            (bone as u32, (-((distance - nearest) / blend_width).powi(2)).exp())
        })
        .filter(|&(_, weight)| weight >= cutoff)
        .collect();
    normalize(&mut weights);
    if let Some(position) = weights.iter().position(|w| w.0 == 0) {
        let torso = weights[position].1;
        let u = ((point[0] + SPINE_BLEND) / (2.0 * SPINE_BLEND)).clamp(0.0, 1.0);
        let chest = u * u * (3.0 - 2.0 * u);
        weights.remove(position);
        for (bone, share) in [(0, 1.0 - chest), (1, chest)] {
            if torso * share >= cutoff {
                weights.push((bone, torso * share));
            }
        }
        // The dropped share (below the cutoff) goes back to the larger half.
        normalize(&mut weights);
        weights.sort_by_key(|w| w.0);
    }
    weights
}

/// Linear-blend skinning: `x' = Σ_b w_b A_b(x)`.
pub(crate) fn skin(
    template: &[Vector],
    weights: &[Vec<(u32, f64)>],
    transforms: &[Affine],
) -> Vec<Vector> {
    template
        .iter()
        .zip(weights)
        .map(|(&point, influences)| {
            influences.iter().fold([0.0; 3], |sum, &(bone, weight)| {
                add(sum, scale(transforms[bone as usize].apply(point), weight))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn neutral_rest_is_the_identity_on_every_bone() {
        let bones = rest_skeleton();
        assert_eq!(bones.len(), NUM_BONES);
        for transform in bone_transforms(&bones, &StyleParameters::NEUTRAL, &PoseParameters::rest())
        {
            let moved = transform.apply([0.3, -0.2, 0.7]);
            assert!(norm(sub(moved, [0.3, -0.2, 0.7])) < 1e-12);
        }
    }

    #[test]
    fn joints_stay_attached_under_style_and_pose() {
        let bones = rest_skeleton();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let style = StyleParameters::random(&mut rng, 0.7, 1.35);
        let pose = PoseParameters::random(&mut rng, 1.0);
        let transforms = bone_transforms(&bones, &style, &pose);
        for (index, bone) in bones.iter().enumerate().skip(1) {
            // The child's joint, moved by the child, lands where the parent moves it.
            let by_child = transforms[index].apply(bone.cone.a);
            let by_parent = transforms[bone.parent].apply(bone.cone.a);
            assert!(norm(sub(by_child, by_parent)) < 1e-12, "{}", bone.name);
        }
        // A leg's length scales by its style factor and is kept by the pose (rigid per bone).
        let thigh = &bones[6];
        let moved = sub(transforms[6].apply(thigh.cone.b), transforms[6].apply(thigh.cone.a));
        let rest = norm(sub(thigh.cone.b, thigh.cone.a));
        assert!((norm(moved) - rest * style.front_leg_length).abs() < 1e-12);
    }

    #[test]
    fn the_collision_check_sees_legs_that_meet_and_accepts_the_rest_pose() {
        let bones = rest_skeleton();
        let neutral = StyleParameters::NEUTRAL;
        let check = CollisionCheck::new(&bones, &neutral, 1.0);
        assert!(check.colliding(&PoseParameters::rest()).is_empty());
        // The front left thigh swung 60° back (a positive rotation about y takes a foot
        // backward) and the hind left thigh 60° forward: the two
        // left legs cross under the belly.
        let mut pose = PoseParameters::rest();
        pose.rotations[6] = [0.0, 1.05, 0.0];
        pose.rotations[10] = [0.0, -1.05, 0.0];
        let hits = check.colliding(&pose);
        let names: Vec<[&str; 2]> =
            hits.iter().map(|&(b, c)| [BONE_NAMES[b], BONE_NAMES[c]]).collect();
        assert!(
            names.iter().any(|n| n.iter().all(|n| n.contains("left") && !n.contains("thigh"))),
            "{names:?}"
        );
        assert!(names.iter().flatten().all(|n| !n.contains("right")), "{names:?}");
        // The same swings in the other directions open the legs apart.
        pose.rotations[6] = [0.0, -0.5, 0.0];
        pose.rotations[10] = [0.0, 0.5, 0.0];
        assert!(check.colliding(&pose).is_empty());
        // A knee folded under the belly is a neighbour of the torso, not a collision.
        let mut folded = PoseParameters::rest();
        folded.rotations[11] = [0.0, 1.4, 0.0];
        assert!(check.colliding(&folded).is_empty());
    }

    #[test]
    fn the_spine_split_is_a_smoothstep_between_the_halves() {
        let bones = rest_skeleton();
        // On the back of the torso: only the two halves, the chest's share growing along x.
        let mut previous = 0.0;
        for x in [-0.45, -0.3, -0.1, 0.0, 0.1, 0.3] {
            let weights = skinning_weights(&bones, [x, 0.0, 0.42], 0.12);
            let total: f64 = weights.iter().map(|w| w.1).sum();
            assert!((total - 1.0).abs() < 1e-12);
            let chest: f64 = weights.iter().filter(|w| w.0 == 1).map(|w| w.1).sum();
            assert!(chest >= previous, "x = {x}: {weights:?}");
            previous = chest;
        }
        let at = |x: f64| skinning_weights(&bones, [x, 0.0, 0.42], 0.12);
        assert!(at(-0.45).iter().all(|w| w.0 != 1), "{:?}", at(-0.45));
        let middle = at(0.0);
        assert_eq!(middle.len(), 2);
        assert!((middle[0].1 - 0.5).abs() < 1e-12 && (middle[1].1 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn weights_are_a_partition_of_unity_and_local() {
        let bones = rest_skeleton();
        let on_head_tip = [1.50 + 0.17, 0.0, 0.48];
        let weights = skinning_weights(&bones, on_head_tip, 0.05);
        assert_eq!(weights.len(), 1);
        assert_eq!(weights[0], (3, 1.0));
        let near_knee = [0.52 + 0.155, HIP_OFFSET, -0.65];
        let weights = skinning_weights(&bones, near_knee, 0.05);
        let total: f64 = weights.iter().map(|w| w.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
        let bones_used: Vec<u32> = weights.iter().map(|w| w.0).collect();
        assert!(bones_used.contains(&6) && bones_used.contains(&7), "{weights:?}");
    }
}
