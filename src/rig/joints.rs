//! The rig's vocabulary: the humanoid bones in hierarchy order, their names per preset
//! (VRM 1.0, Mixamo, Blender), and the joints that place them.

use glam::Vec3;

/// The bones of the rig, in hierarchy order (parents first).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Bone {
    Hips,
    Spine,
    Chest,
    UpperChest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    LeftToes,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
    RightToes,
}

impl Bone {
    /// Each arm's root, middle and end joint (shoulder, elbow, wrist), the left first.
    pub const ARMS: [[Bone; 3]; 2] = [
        [Bone::LeftUpperArm, Bone::LeftLowerArm, Bone::LeftHand],
        [Bone::RightUpperArm, Bone::RightLowerArm, Bone::RightHand],
    ];
    /// Each leg's root, middle and end joint (hip, knee, ankle), the left first.
    pub const LEGS: [[Bone; 3]; 2] = [
        [Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot],
        [Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot],
    ];
    pub const ALL: [Bone; 22] = [
        Bone::Hips,
        Bone::Spine,
        Bone::Chest,
        Bone::UpperChest,
        Bone::Neck,
        Bone::Head,
        Bone::LeftShoulder,
        Bone::LeftUpperArm,
        Bone::LeftLowerArm,
        Bone::LeftHand,
        Bone::RightShoulder,
        Bone::RightUpperArm,
        Bone::RightLowerArm,
        Bone::RightHand,
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::LeftToes,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
        Bone::RightFoot,
        Bone::RightToes,
    ];

    pub fn parent(self) -> Option<Bone> {
        use Bone::*;
        Some(match self {
            Hips => return None,
            Spine | LeftUpperLeg | RightUpperLeg => Hips,
            Chest => Spine,
            UpperChest => Chest,
            Neck | LeftShoulder | RightShoulder => UpperChest,
            Head => Neck,
            LeftUpperArm => LeftShoulder,
            LeftLowerArm => LeftUpperArm,
            LeftHand => LeftLowerArm,
            RightUpperArm => RightShoulder,
            RightLowerArm => RightUpperArm,
            RightHand => RightLowerArm,
            LeftLowerLeg => LeftUpperLeg,
            LeftFoot => LeftLowerLeg,
            LeftToes => LeftFoot,
            RightLowerLeg => RightUpperLeg,
            RightFoot => RightLowerLeg,
            RightToes => RightFoot,
        })
    }

    /// The VRM 1.0 humanoid bone name.
    pub fn vrm(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "hips",
            Spine => "spine",
            Chest => "chest",
            UpperChest => "upperChest",
            Neck => "neck",
            Head => "head",
            LeftShoulder => "leftShoulder",
            LeftUpperArm => "leftUpperArm",
            LeftLowerArm => "leftLowerArm",
            LeftHand => "leftHand",
            RightShoulder => "rightShoulder",
            RightUpperArm => "rightUpperArm",
            RightLowerArm => "rightLowerArm",
            RightHand => "rightHand",
            LeftUpperLeg => "leftUpperLeg",
            LeftLowerLeg => "leftLowerLeg",
            LeftFoot => "leftFoot",
            LeftToes => "leftToes",
            RightUpperLeg => "rightUpperLeg",
            RightLowerLeg => "rightLowerLeg",
            RightFoot => "rightFoot",
            RightToes => "rightToes",
        }
    }

    /// The Mixamo name (without the `mixamorig:` prefix).
    pub fn mixamo(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "Hips",
            Spine => "Spine",
            Chest => "Spine1",
            UpperChest => "Spine2",
            Neck => "Neck",
            Head => "Head",
            LeftShoulder => "LeftShoulder",
            LeftUpperArm => "LeftArm",
            LeftLowerArm => "LeftForeArm",
            LeftHand => "LeftHand",
            RightShoulder => "RightShoulder",
            RightUpperArm => "RightArm",
            RightLowerArm => "RightForeArm",
            RightHand => "RightHand",
            LeftUpperLeg => "LeftUpLeg",
            LeftLowerLeg => "LeftLeg",
            LeftFoot => "LeftFoot",
            LeftToes => "LeftToeBase",
            RightUpperLeg => "RightUpLeg",
            RightLowerLeg => "RightLeg",
            RightFoot => "RightFoot",
            RightToes => "RightToeBase",
        }
    }

    /// Blender / Rigify style, sides as `.L` / `.R`.
    pub fn blender(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "hips",
            Spine => "spine",
            Chest => "chest",
            UpperChest => "upper_chest",
            Neck => "neck",
            Head => "head",
            LeftShoulder => "shoulder.L",
            LeftUpperArm => "upper_arm.L",
            LeftLowerArm => "forearm.L",
            LeftHand => "hand.L",
            RightShoulder => "shoulder.R",
            RightUpperArm => "upper_arm.R",
            RightLowerArm => "forearm.R",
            RightHand => "hand.R",
            LeftUpperLeg => "thigh.L",
            LeftLowerLeg => "shin.L",
            LeftFoot => "foot.L",
            LeftToes => "toe.L",
            RightUpperLeg => "thigh.R",
            RightLowerLeg => "shin.R",
            RightFoot => "foot.R",
            RightToes => "toe.R",
        }
    }
}

/// A naming preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Naming {
    Vrm,
    Mixamo { prefix: bool },
    Blender,
}

impl Naming {
    pub fn name(self, b: Bone) -> String {
        match self {
            Naming::Vrm => b.vrm().to_string(),
            Naming::Mixamo { prefix: true } => format!("mixamorig:{}", b.mixamo()),
            Naming::Mixamo { prefix: false } => b.mixamo().to_string(),
            Naming::Blender => b.blender().to_string(),
        }
    }
}

/// One joint of the rig.
#[derive(Clone, Debug)]
pub struct Joint {
    pub bone: Bone,
    pub parent: Option<usize>,
    pub position: Vec3,
    /// Where the bone points: its main child's joint, or an end point for leaves.
    pub tail: Vec3,
    /// 0 (a guess from proportions) to 1 (placed on a clear feature).
    pub confidence: f32,
}

/// The humanoid rig, in the frame of the skeleton it was built from.
#[derive(Clone, Debug)]
pub struct Rig {
    pub joints: Vec<Joint>,
    pub up: Vec3,
    pub front: Vec3,
    /// Standing height estimated from the skeleton (model units).
    pub height: f32,
}

impl Rig {
    pub fn get(&self, b: Bone) -> Option<&Joint> {
        self.joints.iter().find(|j| j.bone == b)
    }
    pub fn index(&self, b: Bone) -> Option<usize> {
        self.joints.iter().position(|j| j.bone == b)
    }
}

/// Sets each joint's `parent` to the index of its bone's parent bone in `joints`.
pub fn link_parents(joints: &mut [Joint]) {
    let bones: Vec<Bone> = joints.iter().map(|j| j.bone).collect();
    for j in joints.iter_mut() {
        j.parent = j
            .bone
            .parent()
            .and_then(|pb| bones.iter().position(|&b| b == pb));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hierarchy_is_rooted_at_the_hips_and_parents_come_first() {
        for (i, b) in Bone::ALL.iter().enumerate() {
            match b.parent() {
                None => assert_eq!(*b, Bone::Hips),
                Some(p) => assert!(Bone::ALL.iter().position(|x| *x == p).unwrap() < i),
            }
        }
    }

    #[test]
    fn presets_name_every_bone_uniquely() {
        for n in [
            Naming::Vrm,
            Naming::Mixamo { prefix: true },
            Naming::Mixamo { prefix: false },
            Naming::Blender,
        ] {
            let names: std::collections::HashSet<String> =
                Bone::ALL.iter().map(|b| n.name(*b)).collect();
            assert_eq!(names.len(), Bone::ALL.len());
        }
        assert_eq!(
            Naming::Mixamo { prefix: true }.name(Bone::LeftUpperArm),
            "mixamorig:LeftArm"
        );
        assert_eq!(Naming::Blender.name(Bone::RightLowerLeg), "shin.R");
        assert_eq!(Naming::Vrm.name(Bone::LeftToes), "leftToes");
    }
}
