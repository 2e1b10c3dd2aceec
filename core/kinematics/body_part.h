#pragma once
/// The 15 body parts of the paper's Eq. 3 and the six chains of its Section 4.

#include <array>
#include <optional>
#include <span>
#include <string_view>

namespace mimic {

/// A rigid body part of the performer (and the DB link that stands for it).
enum class BodyPart : int {
  kTorso = 0,
  kPelvis,
  kHead,
  kLeftUpperArm,
  kLeftLowerArm,
  kLeftHand,
  kRightUpperArm,
  kRightLowerArm,
  kRightHand,
  kLeftUpperLeg,
  kLeftLowerLeg,
  kLeftFoot,
  kRightUpperLeg,
  kRightLowerLeg,
  kRightFoot,
};
inline constexpr int kNumBodyParts = 15;

/// All body parts in enum order.
const std::array<BodyPart, kNumBodyParts>& AllBodyParts();

/// The part's name, which is also the name of its link in the DB URDF ("torso", "l_upper_arm", ...).
std::string_view BodyPartName(BodyPart part);

/// The part named `name` (as BodyPartName spells it), or nullopt.
std::optional<BodyPart> BodyPartFromName(std::string_view name);

/// The six kinematic chains of the paper's Section 4, each solved on its own in calibration.
enum class Chain : int { kHead = 0, kTorso, kLeftArm, kRightArm, kLeftLeg, kRightLeg };
inline constexpr int kNumChains = 6;

/// The chain's name ("head", "torso", "left_arm", ...).
std::string_view ChainName(Chain chain);

/// The parts a chain moves (distal of its parent part), e.g. left arm: upper arm, lower arm, hand.
/// The torso chain moves the pelvis (its parent is the torso, through the waist).
std::span<const BodyPart> ChainParts(Chain chain);

/// The part whose pose anchors the chain (the paper's parent pose, from Arun's fit).
BodyPart ChainParent(Chain chain);

}  // namespace mimic
