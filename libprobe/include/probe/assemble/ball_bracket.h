// A bracket of mirror-ball photos cropped by hand (`probe assemble --ball`): frames of different
// sizes, the ball a little off in each. Every frame's ball is found (ball/find_ball.h's
// locateMirrorBall, on its colour codes) or given, and the frame is resampled to one
// S x S square centred on its ball and scaled so that the ball fills it: the ball's outline
// becomes the square's inscribed circle in every frame, and the bracket goes on as an ordinary one
// (response, deghosting, merge). The resampling is align.h's warpFrame (bicubic on codes, clipped
// codes kept out) with a similarity per frame; the square's corners outside a frame are marked
// uncovered, so the merge leaves them to the frames that cover them (or writes 0 there).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/core/circle.h"
#include "probe/core/image.h"

namespace probe {

// The side of the common square: twice the largest radius found (no frame is shrunk, so none
// loses detail; the smaller balls are magnified by at most the ratio of radii, a few percent for a
// hand crop) or twice the median.
enum class BallSquareSize { Largest, Median };

struct BallBracketOptions {
  std::optional<Circle> circle;  // given: every frame's ball (no search); otherwise found per frame
  BallSquareSize size = BallSquareSize::Largest;
};

struct BallBracketFrame {
  Circle circle;       // the ball in the frame as loaded, continuous pixel coordinates
  bool found = false;  // false: given
  double support = 1;  // fraction of the visible rim with an edge on the circle (1 when given)
  double visible = 1;  // fraction of the rim inside the frame
  double rms = 0;      // fit RMS, pixels
  // Found knowing the radius the other frames' balls have (BallRadiusPrior): its rim alone did
  // not convince (under half its length supported), or its circle was not the others' ball.
  bool withPrior = false;
  // The bracket's circle: no circle of the bracket's radius convinced in this frame (a mostly
  // clipped frame shows no rim), and the frames are of one size with at least half of them agreeing
  // on one circle (a tripod's): the frame takes the median of theirs.
  bool bracketCircle = false;
  int width = 0, height = 0;  // the frame's size as loaded
};

struct BallBracketResult {
  std::vector<BallBracketFrame> frames;
  int size = 0;   // the square's side S
  Circle circle;  // the ball in the square: its inscribed circle (S/2, S/2, S/2)
};

// The float image locateMirrorBall searches in a frame (BallPixels::DisplayCodes): its colour
// codes (the first three channels; the first alone of a grey image), in code units. Codes are a
// monotone function of the irradiance per channel, so the rim's edges are where they are in the
// radiance.
Image codeColour(const CodeImage& image);

// Finds (or takes) each frame's ball and resamples every frame to the common square in place; the
// bracket's frames may differ in size (loadBracket with FrameSizes::Any). A frame whose ball does
// not convince alone, or whose circle's radius is off the others' median by over 3 %, is searched
// again knowing that radius; a frame still without its ball, when the frames are of one size and
// at least half of them agree on one circle (a tripod bracket), takes the median of the agreeing
// circles. Throws probe::Error
// naming the frame whose ball is not found (ErrorTopic::MirrorBallCircle: "give its circle with
// --ball cx,cy,r"), and for a given circle that does not lie in some frame.
BallBracketResult centreBallBracket(Bracket& bracket, const BallBracketOptions& options = {});

}  // namespace probe
