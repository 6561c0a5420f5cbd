// image.h - prtbake's own float image and its files. OpenImageIO is used only in image_io.cpp, which is built
// as the module libprtbake-image.so and loaded on the first call of readImage, writeImage or drawText
// (image_module.cpp), or of decodeImage: a program that reads and writes no image never loads OpenImageIO. If the module cannot
// be loaded, these calls fail with a message saying so.
//
// An Image is linear float RGB(A...) pixels, row-major from the top row: pixel (x, y) channel c is
// pixels[(y * width + x) * channels + c]. readImage reads anything OpenImageIO reads (.hdr, .exr, .png, ...);
// 8-bit formats are converted to float by OpenImageIO (values in [0, 1], no colour-space conversion). At
// most the first 4 channels are read, in strips of rows, so that memory grows only as pixels are decoded (a
// truncated or forged header costs one strip). Refused, with the file named: what is not a regular file (a
// FIFO would block), more than 2^28 pixels, a data window of another size than the display window (a
// cropped EXR), non-finite pixel values.
// writeImage writes by the file's extension; 8-bit formats (.png, .jpg) get the values as given (callers
// tone-map and encode first), float formats (.exr, .hdr) get linear float. Writes are atomic: a temporary
// file in the destination folder, renamed into place only when complete.
#pragma once

#include <string>
#include <vector>

namespace prt {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;
  // Optional channel names (one per channel): written as the EXR's channel names, filled by readImage.
  std::vector<std::string> channelNames;
  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), pixels(size_t(w) * h * c, 0.0f) {}
  float* at(int x, int y) { return &pixels[(size_t(y) * width + x) * channels]; }
  const float* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * channels]; }
};

// Reads path into *out. Returns false with *error = "<path>: <problem>". At most maxChannels channels are
// read (the first ones, in the file's order; their names in channelNames). expectWidth x expectHeight (when
// not 0): any other size is refused from the header, before a pixel is decoded.
bool readImage(const std::string& path, Image* out, std::string* error, int maxChannels = 4, int expectWidth = 0, int expectHeight = 0);
// Decodes a PNG or JPEG image held in memory (a glTF texture); name is used in messages. 8-bit and 16-bit
// values come as [0, 1] floats, alpha straight (not premultiplied), no colour-space conversion; the same
// checks as readImage.
bool decodeImage(const std::string& name, const std::string& bytes, Image* out, std::string* error);
// Writes img to path atomically. Returns false with *error = "<path>: <problem>".
bool writeImage(const std::string& path, const Image& img, std::string* error);
// Encodes img as a float32 (half: 16-bit half float) OpenEXR file (zip compression, channelNames when given) into
// *bytes, for a set of files written together (output.h, writeFilesAtomically). name is used in messages.
bool encodeExr(const std::string& name, const Image& img, std::string* bytes, std::string* error, bool half = false);

// Draws text (DejaVu Sans if found, else nothing) into img with its top-left near (x, y), colour rgb.
// Returns false when no font is available (the image is unchanged). For plots.
bool drawText(Image& img, int x, int y, const std::string& text, int size, const float rgb[3]);

}  // namespace prt
