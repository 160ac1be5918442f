// The side of a leg, and the one spelling of the prosthetic side across the toolkit
// (docs/glossary.md, "Prosthetic side"): every command's --prosthetic-side, the run records
// (run.json), the run log header and the parameter files' optional "prosthetic_side" field.
#pragma once

#include <optional>
#include <string_view>

namespace tandem::io {

/// A leg. kNone: no side (a channel such as the pelvis tilt), or a side not recorded (a parameter
/// file or log that does not say which leg it is for).
enum class Side { kLeft, kRight, kNone };

/// "left", "right", "none".
inline const char* to_string(Side s) { return s == Side::kLeft ? "left" : s == Side::kRight ? "right" : "none"; }

/// The one parser of a side as people write it: "left" or "l", "right" or "r", in any case
/// ("LEFT", "L", "Right", "R"). std::nullopt for anything else (the caller names the accepted values).
std::optional<Side> parse_side(std::string_view s);

/// The accepted spellings, for messages: "left or right (also l, r; any case)".
inline constexpr const char* kSideSpellings = "left or right (also l, r; any case)";

/// 'L' / 'R', the one-letter form the eval and sim libraries use; '?' for kNone.
inline char side_letter(Side s) { return s == Side::kLeft ? 'L' : s == Side::kRight ? 'R' : '?'; }
/// 'L'/'l' -> kLeft, 'R'/'r' -> kRight, anything else kNone.
inline Side side_of_letter(char c) {
  return (c == 'L' || c == 'l') ? Side::kLeft : (c == 'R' || c == 'r') ? Side::kRight : Side::kNone;
}
/// The other leg (kNone stays kNone).
inline Side other_side(Side s) { return s == Side::kLeft ? Side::kRight : s == Side::kRight ? Side::kLeft : Side::kNone; }

}  // namespace tandem::io
