// light.h - distant lighting as spherical harmonics: projecting equirectangular environment maps, the
// light file (format "prtbake-light", version 1), and a procedural sky.
//
// Convention: the SH basis of sh.h (real, orthonormal, Condon-Shortley phase, index l(l+1)+m), evaluated at
// glTF world directions (x, y, z), +Y up, no axis swap. The coefficients are of incoming radiance L(w),
// w the direction towards the light: l_i = integral_S2 L(w) Y_i(w) dw, per RGB channel. With a standard
// transfer t (bake.h), exit radiance = albedo/pi * sum_i l_i t_i.
//
// Equirectangular (latitude-longitude) orientation. A W x H image, pixel column i, row j (row 0 the top
// row), covers u in [i/W, (i+1)/W], v in [j/H, (j+1)/H], with
//     theta = pi v (angle from +Y: row 0 touches the zenith +Y, the last row the nadir -Y),
//     phi   = 2 pi u,
//     direction = (sin(theta) cos(phi), cos(theta), sin(theta) sin(phi)).
// So the left edge (u = 0) and the right edge look along +X, u = 1/4 along +Z, u = 1/2 along -X,
// u = 3/4 along -Z, and the horizon is the middle row boundary (v = 1/2). Seen from the inside with +Y up,
// the image is not mirrored: moving right in the image turns right.
//
// Projection: the image is the piecewise-constant function of its pixels, and each pixel's integral of
// L Y_i is taken over the pixel's exact extent in (theta, phi), with the solid angle sin(theta) dtheta dphi
// (a pixel of row j covers (2 pi / W) (cos(theta_j) - cos(theta_j+1))). In phi the integral is exact: on a
// circle of latitude every Y_i of band l < bands is a trigonometric polynomial of degree <= bands - 1 in
// phi, whose coefficients a discrete Fourier transform of 2 bands - 1 samples gives exactly, and whose
// integral over each pixel is closed-form. In theta the integrands (those coefficients times sin(theta))
// are trigonometric polynomials of degree <= bands, integrated per row by a Gauss-Legendre rule with as many
// points as its error bound needs to be below rounding (4 for the usual 1024 rows, up to 22 for a single
// row). So every image, of any size (1 x 1 included), is projected exactly up to rounding (tested against
// an independent rule to 1e-12).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "prt/scene/image.h"

namespace prt {

constexpr int kLightVersion = 1;

struct ShLight {
  int bands = 0;
  std::vector<std::array<double, 3>> rgb;  // [coefficient] = (r, g, b), bands^2 entries
  std::string source;                      // the environment's file name, for the record
  std::vector<std::string> warnings;       // lightFromEnvironment's (negative pixels); not in the file
};

// The direction of the equirect coordinates (u, v) in [0, 1]^2 (see above).
void equirectDirection(double u, double v, double dir[3]);

// Projects an equirectangular image (channels: 1 = grey, else the first three are RGB) into bands SH bands.
// Precondition: 1 <= bands <= kMaxBands, img non-empty.
ShLight projectEquirect(const Image& img, int bands);

// Radiance of the SH lighting in a unit direction (world frame).
std::array<double, 3> evaluateLight(const ShLight& light, const double dir[3]);

// The light file. writeLight is atomic; readLight validates and names the file in every error.
bool writeLight(const std::string& path, const ShLight& light, std::string* error);
bool readLight(const std::string& path, ShLight* out, std::string* error);

// Loads an environment image and projects it: `prtbake light`.
bool lightFromEnvironment(const std::string& envPath, int bands, ShLight* out, std::string* error);

// A procedural sky, in linear radiance: a vertical gradient from the horizon colour to the zenith colour
// (by elevation, sin(elevation)^0.5), a darker ground below the horizon, and a sun disk of the given
// angular radius with a soft glow around it. Directions by the equirect convention above; the sun's
// direction is (cos(el) cos(az), sin(el), cos(el) sin(az)).
struct SkySettings {
  int width = 512, height = 256;
  double sunElevationDeg = 35.0, sunAzimuthDeg = 60.0;
  double sunRadiusDeg = 2.5;
  double sunRadiance = 300.0;  // inside the disk, white
  std::array<double, 3> zenith{0.25, 0.45, 0.95};
  std::array<double, 3> horizon{0.85, 0.9, 1.0};
  std::array<double, 3> ground{0.25, 0.22, 0.2};
};
std::string skyProblem(const SkySettings& s);  // empty if valid, else naming the sky option
Image makeSky(const SkySettings& s);

}  // namespace prt
