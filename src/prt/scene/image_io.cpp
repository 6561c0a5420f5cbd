// image_io.cpp - the OpenImageIO side of image.h, built as the module libprtbake-image.so (CMake target
// prtbake-image), which image_module.cpp loads on the first image read or write. The only translation unit
// that includes OpenImageIO: linked into every executable, OpenImageIO and the 250 libraries it pulls in
// (OpenVDB, GDAL, OpenCV, ...) cost 0.2 s and 125 MiB of resident memory at every start, before main, for a
// bake that reads no image at all.
#include "prt/scene/image.h"

#include <unistd.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace prt {
namespace image_io {

namespace {
std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}
}  // namespace

namespace {
// Reads the opened image `in` (named `name` in messages) into *out: the checks and the strip-wise read of
// image.h.
bool readOpened(OIIO::ImageInput& in, const std::string& name, Image* out, std::string* error, int maxChannels, int expectWidth = 0,
                int expectHeight = 0) {
  const OIIO::ImageSpec& spec = in.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1) {
    *error = name + ": not a 2D image";
    return false;
  }
  if (expectWidth > 0 && (spec.width != expectWidth || spec.height != expectHeight)) {
    *error = name + ": the image is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ", not " +
             std::to_string(expectWidth) + "x" + std::to_string(expectHeight);
    return false;
  }
  const uint64_t pixels = uint64_t(spec.width) * uint64_t(spec.height);
  if (pixels > (uint64_t(1) << 28)) {
    *error = name + ": image too large (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ")";
    return false;
  }
  // A cropped or overscanned image (an EXR whose data window is smaller or larger than its display window)
  // has no defined mapping of its pixels to the frame they belong to. (A window of the same size at an
  // offset, as a PNG's oFFs chunk gives, is the whole image.)
  if (spec.width != spec.full_width || spec.height != spec.full_height) {
    *error = name + ": its data window (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " at " +
             std::to_string(spec.x) + ", " + std::to_string(spec.y) + ") is not its display window (" + std::to_string(spec.full_width) +
             "x" + std::to_string(spec.full_height) + " at " + std::to_string(spec.full_x) + ", " + std::to_string(spec.full_y) +
             "): cropped images are not supported";
    return false;
  }
  // At most 4 channels are read (RGBA: what any caller uses), in strips of rows, the pixels growing as
  // they are decoded: a truncated or forged file fails at its first strip having cost one strip, not the
  // whole declared image (a 53-byte .hdr declaring 16384 x 16384 pixels took 3.2 GB of zeros and 9 s
  // before its read failed; a 10 KB EXR of 1024 channels asked for 43 GB). The declared size is no guide:
  // valid images compress by 20,000:1 and more (DWAB, 1-bit PNG).
  const int channels = std::min(spec.nchannels, std::max(1, maxChannels));
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = channels;
  for (int c = 0; c < channels; ++c) img.channelNames.push_back(c < int(spec.channelnames.size()) ? spec.channelnames[size_t(c)] : "");
  const size_t rowFloats = size_t(spec.width) * size_t(channels);
  const int strip = int(std::max<size_t>(1, std::min<size_t>(size_t(spec.height), (size_t(16) << 20) / (rowFloats * sizeof(float)))));
  for (int y = 0; y < spec.height; y += strip) {
    const int rows = std::min(strip, spec.height - y);
    img.pixels.resize(size_t(y + rows) * rowFloats);
    if (!in.read_scanlines(0, 0, spec.y + y, spec.y + y + rows, 0, 0, channels, OIIO::TypeDesc::FLOAT,
                           img.pixels.data() + size_t(y) * rowFloats)) {
      *error = name + ": " + in.geterror();
      return false;
    }
  }
  in.close();
  for (float v : img.pixels)
    if (!std::isfinite(v)) {
      *error = name + ": the image has non-finite pixel values";
      return false;
    }
  *out = std::move(img);
  return true;
}
}  // namespace

bool readImage(const std::string& path, Image* out, std::string* error, int maxChannels, int expectWidth, int expectHeight) {
  *out = Image();
  // Not a FIFO or a device (opening one would wait for a writer for ever), not a directory.
  std::error_code sec;
  const auto status = std::filesystem::status(path, sec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    *error = path + ": not a regular file";
    return false;
  }
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::string msg = OIIO::geterror();
    if (msg.empty()) msg = "cannot open the image";
    *error = path + ": " + msg;
    return false;
  }
  return readOpened(*in, path, out, error, maxChannels, expectWidth, expectHeight);
}

bool decodeImage(const std::string& name, const std::string& bytes, Image* out, std::string* error) {
  *out = Image();
  // The format by its signature (glTF allows PNG and JPEG; the name's extension is what OpenImageIO goes by).
  const auto starts = [&](const char* sig, size_t n) { return bytes.size() >= n && bytes.compare(0, n, sig, n) == 0; };
  const char* ext = starts("\x89PNG\r\n\x1a\n", 8) ? "png" : starts("\xff\xd8\xff", 3) ? "jpg" : nullptr;
  if (!ext) {
    *error = name + ": not a PNG or JPEG image";
    return false;
  }
  OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);               // glTF's alpha is straight, not premultiplied
  const std::string fakeName = std::string("texture.") + ext;  // the reader goes by the extension
  auto in = OIIO::ImageInput::create(ext);
  OIIO::ImageSpec spec;
  if (in && (!in->set_ioproxy(&proxy) || !in->open(fakeName, spec, config))) {
    std::string msg = in->geterror();
    *error = name + ": " + (msg.empty() ? std::string("cannot decode the image") : msg);
    return false;
  }
  if (!in) {
    std::string msg = OIIO::geterror();
    if (msg.empty()) msg = "cannot decode the image";
    *error = name + ": " + msg;
    return false;
  }
  return readOpened(*in, name, out, error, 4);
}

bool writeImage(const std::string& path, const Image& img, std::string* error) {
  if (img.width <= 0 || img.height <= 0 || img.channels <= 0) {
    *error = path + ": empty image";
    return false;
  }
  const std::string ext = lowerExtension(path);
  const bool eightBit = ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tga";
  // The temporary file keeps the extension, which is how OpenImageIO picks the format: .NAME.tmp-PID.EXT,
  // NAME cut short where the whole would pass the file system's limit on a name (NAME_MAX bytes).
  const std::filesystem::path p(path);
  const std::string suffix = ".tmp-" + std::to_string(::getpid()) + ext;
  std::string stem = p.stem().string();
  if (1 + stem.size() + suffix.size() > size_t(NAME_MAX) && 1 + suffix.size() < size_t(NAME_MAX))
    stem.resize(size_t(NAME_MAX) - 1 - suffix.size());
  const std::string tmpName = "." + stem + suffix;
  const std::string tmp = (p.parent_path() / tmpName).string();
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) {
    *error = path + ": no image writer for this file type (" + OIIO::geterror() + ")";
    return false;
  }
  // Float formats get 32-bit float: half tops out at 65504, below a sun's radiance (a sky with
  // --sun-radiance 1e5 came back as infinity).
  OIIO::ImageSpec spec(img.width, img.height, img.channels, eightBit ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  if (ext == ".exr") spec.attribute("compression", "zip");
  if (img.channelNames.size() == size_t(img.channels)) spec.channelnames = img.channelNames;
  bool ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::FLOAT, img.pixels.data()) && out->close();
  if (!ok) {
    *error = path + ": " + out->geterror();
    out.reset();
    std::remove(tmp.c_str());
    return false;
  }
  out.reset();
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    *error = path + ": cannot rename the temporary file into place: " + ec.message();
    return false;
  }
  return true;
}

bool encodeExr(const std::string& name, const Image& img, std::string* bytes, std::string* error, bool half) {
  if (img.width <= 0 || img.height <= 0 || img.channels <= 0) {
    *error = name + ": empty image";
    return false;
  }
  auto out = OIIO::ImageOutput::create("exr");
  if (!out) {
    *error = name + ": no OpenEXR writer (" + OIIO::geterror() + ")";
    return false;
  }
  std::vector<unsigned char> buffer;
  OIIO::Filesystem::IOVecOutput proxy(buffer);
  OIIO::ImageSpec spec(img.width, img.height, img.channels, half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  // No time stamp (OpenImageIO would record the time of writing as capDate): the same pixels give the same
  // bytes, so bakes stay bit-identical files and merged shards equal one whole bake.
  spec.attribute("DateTime", "");
  if (img.channelNames.size() == size_t(img.channels)) spec.channelnames = img.channelNames;
  if (!out->set_ioproxy(&proxy) || !out->open(name, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, img.pixels.data()) || !out->close()) {
    *error = name + ": " + out->geterror();
    return false;
  }
  bytes->assign(buffer.begin(), buffer.end());
  return true;
}

bool drawText(Image& img, int x, int y, const std::string& text, int size, const float rgb[3]) {
  const char* fonts[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/truetype/DejaVuSans.ttf"};
  std::string font;
  for (const char* f : fonts)
    if (std::filesystem::exists(f)) font = f;
  if (font.empty() || img.channels < 3) return false;
  OIIO::ImageSpec spec(img.width, img.height, img.channels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec, img.pixels.data());  // wraps the pixels
  std::vector<float> color(img.channels, 1.0f);
  for (int c = 0; c < 3; ++c) color[c] = rgb[c];
  return OIIO::ImageBufAlgo::render_text(buf, x, y + size, text, size, font, color);
}

}  // namespace image_io
}  // namespace prt

// The module's entry points, looked up by name (image_module.cpp); C++ types across them are fine, since the
// module is built by the same compiler and standard library as the program that loads it.
extern "C" {
bool prtbakeReadImage(const std::string& path, prt::Image* out, std::string* error, int maxChannels, int expectWidth, int expectHeight) {
  return prt::image_io::readImage(path, out, error, maxChannels, expectWidth, expectHeight);
}
bool prtbakeEncodeExr(const std::string& name, const prt::Image& img, std::string* bytes, std::string* error, bool half) {
  return prt::image_io::encodeExr(name, img, bytes, error, half);
}
bool prtbakeDecodeImage(const std::string& name, const std::string& bytes, prt::Image* out, std::string* error) {
  return prt::image_io::decodeImage(name, bytes, out, error);
}
bool prtbakeWriteImage(const std::string& path, const prt::Image& img, std::string* error) {
  return prt::image_io::writeImage(path, img, error);
}
bool prtbakeDrawText(prt::Image& img, int x, int y, const std::string& text, int size, const float rgb[3]) {
  return prt::image_io::drawText(img, x, y, text, size, rgb);
}
}
