#include "core/image/frame.h"

#include <png.h>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <new>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/image/png_reader.h"
#include "core/image/row_conversion.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr std::array<std::uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
constexpr std::array<std::uint8_t, 4> kIdat = {'I', 'D', 'A', 'T'};
constexpr std::array<std::uint8_t, 4> kIend = {'I', 'E', 'N', 'D'};
// Compressed image data a valid stream may hold besides its last row's: the end of its last
// deflate block, stored-block headers and the Adler-32, a few bytes; more is data the header
// has no rows for.
constexpr std::size_t kStreamEndSlackBytes = 1024;

int BitsPerSample(const cv::Mat& image) {
  return image.depth() == CV_8U ? 8 : image.depth() == CV_16U ? 16 : 0;
}

std::string DescribeImage(const cv::Mat& image) {
  std::ostringstream out;
  const int depth = image.depth();
  const char* depth_name = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : "non-integer";
  out << image.cols << " x " << image.rows << " px, " << image.channels() << " channel(s), " << depth_name;
  return out.str();
}

std::string ExpectedFormats(const FrameFormat& format) {
  std::ostringstream out;
  out << "expected a " << format.colour_width_px << " x " << format.colour_height_px
      << " RGB PNG (8 or 16 bit) or a " << 2 * format.colour_width_px << " x " << 2 * format.colour_height_px
      << " single-channel 16-bit raw Bayer RGGB PNG";
  return out.str();
}

// The one rule of what the head delivers (DEVICE.md section 6), for a decoded image and for a
// PNG's header alike: which encoding a width x height image of `channels` samples of `bits` bits
// per pixel is, or none.
std::optional<FrameEncoding> MatchFrameFormat(std::int64_t width_px, std::int64_t height_px, int channels,
                                              int bits, const FrameFormat& format) {
  const bool colour_size = width_px == format.colour_width_px && height_px == format.colour_height_px;
  const bool raw_size = width_px == 2 * format.colour_width_px && height_px == 2 * format.colour_height_px;
  if (channels == 3 && colour_size && bits == 8) return FrameEncoding::kRgb8;
  if (channels == 3 && colour_size && bits == 16) return FrameEncoding::kRgb16;
  if (channels == 1 && raw_size && bits == 16) return FrameEncoding::kBayerRggb16;
  return std::nullopt;
}

// The full-scale count of a frame's encoding; for raw frames from their largest count: the sensor
// is 12-bit, and a raw file whose counts exceed 4095 was scaled to 16 bits.
double ColourFullScale(FrameEncoding encoding) { return encoding == FrameEncoding::kRgb8 ? 255.0 : 65535.0; }
double RawFullScale(double max_count) { return max_count <= 4095.0 ? 4095.0 : 65535.0; }

cv::Mat1f ToUnitFloat(const cv::Mat& plane, double full_scale) {
  cv::Mat1f out;
  plane.convertTo(out, CV_32F, 1.0 / full_scale);
  return out;
}

// An image that matched the rule (BGR for colour, one channel for raw) as a ColourFrame.
ColourFrame ConvertFrame(const cv::Mat& image, FrameEncoding encoding) {
  if (encoding == FrameEncoding::kBayerRggb16) {
    double max_count = 0.0;
    cv::minMaxLoc(image, nullptr, &max_count);
    return BinBayerRggb(image, RawFullScale(max_count));
  }
  std::vector<cv::Mat> bgr;
  cv::split(image, bgr);
  ColourFrame frame;
  frame.encoding = encoding;
  frame.full_scale = ColourFullScale(encoding);
  frame.blue = ToUnitFloat(bgr[0], frame.full_scale);
  frame.green = ToUnitFloat(bgr[1], frame.full_scale);
  frame.red = ToUnitFloat(bgr[2], frame.full_scale);
  return frame;
}

// --- PNG reading with libpng (the PNG specification, 3rd edition, sections 5 and 11) ---

const char* PngColourTypeName(int colour_type) {
  switch (colour_type) {
    case PNG_COLOR_TYPE_GRAY: return "greyscale";
    case PNG_COLOR_TYPE_RGB: return "RGB";
    case PNG_COLOR_TYPE_PALETTE: return "indexed colour (palette)";
    case PNG_COLOR_TYPE_GRAY_ALPHA: return "greyscale + alpha";
    case PNG_COLOR_TYPE_RGB_ALPHA: return "RGBA";
  }
  return "unknown colour type";
}

// How many bytes of IDAT data lie beyond `offset` (what libpng has read so far), by the chunks'
// own lengths, up to IEND or the end of the bytes.
std::size_t UnreadImageDataBytes(std::span<const std::uint8_t> png, std::size_t offset) {
  std::size_t unread = 0;
  for (std::size_t at = kPngSignature.size(); png.size() >= 12 && at <= png.size() - 12;) {
    const std::size_t data_start = at + 8;
    const std::size_t data_end =
        data_start + std::min<std::size_t>(BigEndianU32(png, at), png.size() - data_start);
    const auto type = png.subspan(at + 4, 4);
    if (std::equal(kIdat.begin(), kIdat.end(), type.begin()) && data_end > std::max(data_start, offset))
      unread += data_end - std::max(data_start, offset);
    if (std::equal(kIend.begin(), kIend.end(), type.begin()) || data_end > png.size() - 4) break;
    at = data_end + 4;  // past the CRC
  }
  return unread;
}

// libpng's input (the caller's bytes) and its error text. libpng reports an error by calling
// the error function, which must not return: it jumps back to the step that was running.
struct PngSource {
  std::span<const std::uint8_t> bytes;
  std::size_t offset = 0;
  char error[160] = {};
};

void ReadFromSource(png_structp png, png_bytep out, std::size_t length) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (length > source->bytes.size() - source->offset) {
    png_error(png, "the file ends before the image does");
  }
  std::memcpy(out, source->bytes.data() + source->offset, length);
  source->offset += length;
}

[[noreturn]] void RecordError(png_structp png, png_const_charp message) {
  auto* source = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(source->error, sizeof(source->error), "%s", message);
  png_longjmp(png, 1);
}

void IgnoreWarning(png_structp /*png*/, png_const_charp /*message*/) {}

// The steps that call into libpng, each under its own setjmp. Only trivially destructible
// locals live here: a longjmp skips destructors (C++ [csetjmp.syn]).
bool ReadPngInfo(png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);  // every chunk up to the first IDAT; inflates nothing
  return true;
}

// Sets the output layout of OpenCV's images (BGR order, host byte order for 16 bits) and
// returns the bytes of one row libpng will then write, or 0 when it refused.
std::size_t PrepareRows(png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return 0;
  if (png_get_bit_depth(png, info) == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  if (png_get_color_type(png, info) == PNG_COLOR_TYPE_RGB) png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  return png_get_rowbytes(png, info);
}

// Reads the calls [first_call, end_call) of png_read_image's loop: one a row of each pass
// (de-interlacing where needed), row `call % height_px`. The last call ends the image's zlib
// stream and the IDAT chunk it ends in: libpng then inflates whatever follows the last row.
bool ReadPngRows(png_structp png, png_bytepp rows, std::size_t first_call, std::size_t end_call,
                 png_uint_32 height_px) {
  if (setjmp(png_jmpbuf(png))) return false;
  for (std::size_t call = first_call; call < end_call; ++call)
    png_read_row(png, rows[call % height_px], nullptr);
  return true;
}

// Reads the chunks after the image data, up to IEND.
bool ReadPngEnd(png_structp png) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_end(png, nullptr);
  return true;
}

class PngReader {
 public:
  explicit PngReader(PngSource& source)
      : png_(png_create_read_struct(PNG_LIBPNG_VER_STRING, &source, RecordError, IgnoreWarning)),
        info_(png_ ? png_create_info_struct(png_) : nullptr) {
    if (!png_ || !info_) throw std::bad_alloc();
    png_set_read_fn(png_, &source, ReadFromSource);
    // Strict: extra image data, too many IDATs and the like are errors, not warnings.
    png_set_benign_errors(png_, 0);
    // Every ancillary chunk is skipped unread (its CRC still checked): no text or colour
    // profile is inflated, and none is used.
    png_set_keep_unknown_chunks(png_, PNG_HANDLE_CHUNK_NEVER, nullptr, -1);
  }
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;
  ~PngReader() { png_destroy_read_struct(&png_, &info_, nullptr); }

  png_structp png() const { return png_; }
  png_infop info() const { return info_; }

 private:
  png_structp png_;
  png_infop info_;
};

std::string CorruptPng(const PngSource& source) {
  return "frame is a truncated or corrupt PNG (" + std::to_string(source.bytes.size()) +
         " bytes, failed at byte " + std::to_string(source.offset) + ": " + source.error + ")";
}

// The header's check, before anything else is read: the format itself, then what the header
// declares against it.
std::pair<PngHeader, FrameEncoding> CheckPngHeader(std::span<const std::uint8_t> png,
                                                   const FrameFormat& format) {
  if (const std::string problem = format.Check(); !problem.empty()) {
    throw InvalidInputError(problem);
  }
  if (png.size() < kPngSignature.size() ||
      !std::equal(kPngSignature.begin(), kPngSignature.end(), png.begin())) {
    throw InvalidInputError("frame is not a PNG file (" + std::to_string(png.size()) +
                            " bytes, no PNG signature); " + ExpectedFormats(format));
  }
  const std::optional<PngHeader> header = ReadPngHeader(png);
  if (!header) {
    throw InvalidInputError("frame is a truncated or corrupt PNG (" + std::to_string(png.size()) +
                            " bytes, no IHDR chunk after the signature)");
  }
  // A palette image's samples are indices, not counts: never a frame, whatever its depth (16 bits,
  // which would pass as the raw frame's one channel, is not even a palette depth; frame_fuzz
  // found the fast reader decoding one that libpng refuses).
  const int count_channels = header->colour_type == PNG_COLOR_TYPE_PALETTE ? 0 : header->Channels();
  const std::optional<FrameEncoding> encoding =
      MatchFrameFormat(header->width_px, header->height_px, count_channels, header->bits, format);
  if (!encoding) {
    throw InvalidInputError("frame's PNG header declares " + std::to_string(header->width_px) + " x " +
                            std::to_string(header->height_px) + " px, " +
                            PngColourTypeName(header->colour_type) + ", " + std::to_string(header->bits) +
                            "-bit (refused before decoding); " + ExpectedFormats(format));
  }
  return {*header, *encoding};
}

// The pixels, read strictly by libpng into an image of the checked header's size (BGR order
// for colour, host byte order for 16 bits, as OpenCV's own images).
cv::Mat ReadPngPixels(std::span<const std::uint8_t> png, const PngHeader& header) {
  PngSource source{.bytes = png};
  PngReader reader(source);
  if (!ReadPngInfo(reader.png(), reader.info())) throw InvalidInputError(CorruptPng(source));
  png_uint_32 width_px = 0, height_px = 0;
  int bits = 0, colour_type = 0;
  png_get_IHDR(reader.png(), reader.info(), &width_px, &height_px, &bits, &colour_type, nullptr, nullptr,
               nullptr);
  if (width_px != header.width_px || height_px != header.height_px || bits != header.bits ||
      colour_type != header.colour_type) {
    std::snprintf(source.error, sizeof(source.error), "libpng read another header than the IHDR at byte 8");
    throw InvalidInputError(CorruptPng(source));
  }
  cv::Mat image(static_cast<int>(height_px), static_cast<int>(width_px),
                CV_MAKETYPE(bits == 8 ? CV_8U : CV_16U, header.Channels()));
  const std::size_t row_bytes = PrepareRows(reader.png(), reader.info());
  if (row_bytes == 0) throw InvalidInputError(CorruptPng(source));
  // libpng writes whole rows into the image: they must be the image's rows, byte for byte.
  if (row_bytes != image.cols * image.elemSize()) {
    std::snprintf(source.error, sizeof(source.error), "libpng's rows are %zu bytes, not %zu", row_bytes,
                  image.cols * image.elemSize());
    throw InvalidInputError(CorruptPng(source));
  }
  std::vector<png_bytep> rows(height_px);
  for (int v = 0; v < image.rows; ++v) rows[v] = image.ptr(v);
  const std::size_t passes =
      png_get_interlace_type(reader.png(), reader.info()) == PNG_INTERLACE_ADAM7 ? 7 : 1;
  const std::size_t calls = passes * height_px;
  if (!ReadPngRows(reader.png(), rows.data(), 0, calls - 1, height_px))
    throw InvalidInputError(CorruptPng(source));
  // libpng would inflate what follows the last row, all of it, before it says "too much image
  // data": deflated zeros are a gigabyte per megabyte (a 0.9 MB file took 2.1 s of CPU). What
  // is left is counted by the chunks' lengths instead: one row and a stream's end at most.
  if (const std::size_t unread = UnreadImageDataBytes(png, source.offset);
      unread > row_bytes + kStreamEndSlackBytes) {
    throw InvalidInputError(
        "frame is a corrupt PNG (" + std::to_string(png.size()) + " bytes): " + std::to_string(unread) +
        " bytes of compressed image data are left for the last of the " + std::to_string(height_px) +
        " rows its header declares, which needs at most " + std::to_string(row_bytes + kStreamEndSlackBytes) +
        " (refused before inflating them); send a PNG whose header states the image's true size");
  }
  if (!ReadPngRows(reader.png(), rows.data(), calls - 1, calls, height_px))
    throw InvalidInputError(CorruptPng(source));
  // libpng skips a further IDAT chunk after the stream's end unread; it is refused here, as
  // more image data than the header declares.
  if (const std::size_t next = source.offset;
      png.size() - next >= 8 && BigEndianU32(png, next) > 0 &&
      std::equal(kIdat.begin(), kIdat.end(), png.begin() + next + 4)) {
    throw InvalidInputError("frame is a corrupt PNG (" + std::to_string(png.size()) +
                            " bytes): an IDAT chunk at byte " + std::to_string(next) +
                            " follows the end of the image data");
  }
  if (!ReadPngEnd(reader.png())) throw InvalidInputError(CorruptPng(source));
  if (source.offset != png.size()) {
    throw InvalidInputError("frame has " + std::to_string(png.size() - source.offset) +
                            " bytes after the PNG's end chunk (IEND, ending at byte " +
                            std::to_string(source.offset) + "); send the PNG file alone");
  }
  return image;
}

// --- The frame from png_reader.h's rows, converted as each row is unfiltered ---

// A colour frame of `Bytes` bytes per sample (1 or 2), RGB order as stored: each row goes into
// the three float planes while it is in cache.
template <int Bytes>
ColourFrame ReadColourRows(std::span<const std::uint8_t> png, const PngHeader& header,
                           FrameEncoding encoding) {
  ColourFrame frame;
  frame.encoding = encoding;
  frame.full_scale = ColourFullScale(encoding);
  const int width = static_cast<int>(header.width_px), height = static_cast<int>(header.height_px);
  frame.red.create(height, width);
  frame.green.create(height, width);
  frame.blue.create(height, width);
  const float scale = static_cast<float>(1.0 / frame.full_scale);
  ReadPngRows(png, header, [&](int v, const std::uint8_t* row) {
    const auto convert = Bytes == 1 ? ConvertRgb8Row : ConvertRgb16BigEndianRow;
    convert(row, width, scale, frame.red.ptr<float>(v), frame.green.ptr<float>(v), frame.blue.ptr<float>(v));
  });
  return frame;
}

// The raw frame: its counts in host order, then binned (its full scale needs the largest count).
ColourFrame ReadBayerRows(std::span<const std::uint8_t> png, const PngHeader& header) {
  cv::Mat raw(static_cast<int>(header.height_px), static_cast<int>(header.width_px), CV_16UC1);
  std::uint16_t max_count = 0;
  ReadPngRows(png, header, [&](int v, const std::uint8_t* row) {
    max_count = std::max(max_count, ConvertRawBigEndianRow(row, raw.cols, raw.ptr<std::uint16_t>(v)));
  });
  return BinBayerRggb(raw, RawFullScale(max_count));
}

ColourFrame ReadFrameRows(std::span<const std::uint8_t> png, const PngHeader& header,
                          FrameEncoding encoding) {
  switch (encoding) {
    case FrameEncoding::kRgb8: return ReadColourRows<1>(png, header, encoding);
    case FrameEncoding::kRgb16: return ReadColourRows<2>(png, header, encoding);
    case FrameEncoding::kBayerRggb16: break;
  }
  return ReadBayerRows(png, header);
}

}  // namespace

std::string FrameFormat::Check() const {
  if (colour_width_px < 64 || colour_height_px < 64) {
    return "frame format: colour frame must be at least 64 x 64 px";
  }
  if (colour_width_px > kMaxColourSidePx || colour_height_px > kMaxColourSidePx) {
    return "frame format: colour frame must be at most " + std::to_string(kMaxColourSidePx) + " x " +
           std::to_string(kMaxColourSidePx) + " px";
  }
  return {};
}

const char* FrameEncodingName(FrameEncoding encoding) {
  switch (encoding) {
    case FrameEncoding::kRgb8: return "rgb8";
    case FrameEncoding::kRgb16: return "rgb16";
    case FrameEncoding::kBayerRggb16: return "bayer_rggb16";
  }
  return "unknown";
}

ColourFrame BinBayerRggb(const cv::Mat& raw16, double full_scale) {
  const int width = raw16.cols / 2;
  const int height = raw16.rows / 2;
  ColourFrame frame;
  frame.encoding = FrameEncoding::kBayerRggb16;
  frame.full_scale = full_scale;
  frame.red.create(height, width);
  frame.green.create(height, width);
  frame.blue.create(height, width);
  const float scale = static_cast<float>(1.0 / full_scale);
  for (int v = 0; v < height; ++v) {
    const auto* top = raw16.ptr<std::uint16_t>(2 * v);
    const auto* bottom = raw16.ptr<std::uint16_t>(2 * v + 1);
    float* red = frame.red.ptr<float>(v);
    float* green = frame.green.ptr<float>(v);
    float* blue = frame.blue.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      red[u] = scale * top[2 * u];
      green[u] = 0.5f * scale * (static_cast<float>(top[2 * u + 1]) + bottom[2 * u]);
      blue[u] = scale * bottom[2 * u + 1];
    }
  }
  return frame;
}

ColourFrame FrameFromImage(const cv::Mat& image, const FrameFormat& format) {
  if (const std::string problem = format.Check(); !problem.empty()) {
    throw InvalidInputError(problem);
  }
  if (image.empty()) {
    throw InvalidInputError("frame is empty; " + ExpectedFormats(format));
  }
  const std::optional<FrameEncoding> encoding =
      MatchFrameFormat(image.cols, image.rows, image.channels(), BitsPerSample(image), format);
  if (!encoding) {
    throw InvalidInputError("frame is " + DescribeImage(image) + "; " + ExpectedFormats(format));
  }
  return ConvertFrame(image, *encoding);
}

ColourFrame DecodeFrame(std::span<const std::uint8_t> png_bytes, const FrameFormat& format) {
  const auto [header, encoding] = CheckPngHeader(png_bytes, format);
  // Adam7 (which no camera here writes) through libpng; every other file through the fast reader.
  if (header.interlace_method == 1) return ConvertFrame(ReadPngPixels(png_bytes, header), encoding);
  return ReadFrameRows(png_bytes, header, encoding);
}

ColourFrame DecodeFrameWithLibpng(std::span<const std::uint8_t> png_bytes, const FrameFormat& format) {
  const auto [header, encoding] = CheckPngHeader(png_bytes, format);
  return ConvertFrame(ReadPngPixels(png_bytes, header), encoding);
}

std::vector<std::uint8_t> EncodePng(const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    throw std::runtime_error("cannot encode a " + DescribeImage(image) + " image as PNG");
  }
  return bytes;
}

std::vector<std::uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InvalidInputError("cannot open file '" + path + "' for reading");
  }
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw InvalidInputError("error while reading file '" + path + "'");
  }
  return bytes;
}

}  // namespace rivet::core
