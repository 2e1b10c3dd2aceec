#include "core/kinematics/body_part.h"

namespace mimic {
namespace {

constexpr std::array<std::string_view, kNumBodyParts> kPartNames = {
    "torso",       "pelvis",      "head",   "l_upper_arm", "l_lower_arm",
    "l_hand",      "r_upper_arm", "r_lower_arm", "r_hand", "l_upper_leg",
    "l_lower_leg", "l_foot",      "r_upper_leg", "r_lower_leg", "r_foot"};

constexpr std::array<std::string_view, kNumChains> kChainNames = {
    "head", "torso", "left_arm", "right_arm", "left_leg", "right_leg"};

constexpr BodyPart kHeadParts[] = {BodyPart::kHead};
constexpr BodyPart kTorsoParts[] = {BodyPart::kPelvis};
constexpr BodyPart kLeftArmParts[] = {BodyPart::kLeftUpperArm, BodyPart::kLeftLowerArm,
                                      BodyPart::kLeftHand};
constexpr BodyPart kRightArmParts[] = {BodyPart::kRightUpperArm, BodyPart::kRightLowerArm,
                                       BodyPart::kRightHand};
constexpr BodyPart kLeftLegParts[] = {BodyPart::kLeftUpperLeg, BodyPart::kLeftLowerLeg,
                                      BodyPart::kLeftFoot};
constexpr BodyPart kRightLegParts[] = {BodyPart::kRightUpperLeg, BodyPart::kRightLowerLeg,
                                       BodyPart::kRightFoot};

}  // namespace

const std::array<BodyPart, kNumBodyParts>& AllBodyParts() {
  static const std::array<BodyPart, kNumBodyParts> parts = [] {
    std::array<BodyPart, kNumBodyParts> a{};
    for (int i = 0; i < kNumBodyParts; ++i) a[i] = static_cast<BodyPart>(i);
    return a;
  }();
  return parts;
}

std::string_view BodyPartName(BodyPart part) { return kPartNames[static_cast<int>(part)]; }

std::optional<BodyPart> BodyPartFromName(std::string_view name) {
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (kPartNames[i] == name) return static_cast<BodyPart>(i);
  }
  return std::nullopt;
}

std::string_view ChainName(Chain chain) { return kChainNames[static_cast<int>(chain)]; }

std::span<const BodyPart> ChainParts(Chain chain) {
  switch (chain) {
    case Chain::kHead: return kHeadParts;
    case Chain::kTorso: return kTorsoParts;
    case Chain::kLeftArm: return kLeftArmParts;
    case Chain::kRightArm: return kRightArmParts;
    case Chain::kLeftLeg: return kLeftLegParts;
    case Chain::kRightLeg: return kRightLegParts;
  }
  return {};
}

BodyPart ChainParent(Chain chain) {
  switch (chain) {
    case Chain::kLeftLeg:
    case Chain::kRightLeg: return BodyPart::kPelvis;
    default: return BodyPart::kTorso;
  }
}

}  // namespace mimic
