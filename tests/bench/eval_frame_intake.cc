// What a decompression bomb costs the frame intake (issue 11, item 2): a small PNG whose header
// declares a huge image (default 16000 x 16000 RGB, all zero: about 750 KB compressed, 768 MB
// decoded) is given to DecodeFrame with the head's default FrameFormat (2048 x 1500 colour or
// 4096 x 3000 raw). Prints whether it was refused and how, the decode's wall time and the
// process's peak RSS before and after the decode.
//
// The bomb is written row by row with libpng (one zero row in memory), so that making it never
// counts in this process's peak RSS: what is printed is the intake's own cost.
//
// With --oversized-idat ROWS (issue 23 item 7): a header of the head's size (2048 x 1500 RGB,
// 8-bit) whose one IDAT deflates ROWS zero rows instead of 1500, the rest after the image; prints
// the outcome and the CPU time (user + system) of the decode.
//
// Usage: eval_frame_intake [WIDTH HEIGHT] | --oversized-idat ROWS
#include <png.h>
#include <sys/resource.h>
#include <zlib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/image/frame.h"
#include "core/util/error.h"

namespace {

double PeakRssMib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void AppendBytes(png_structp png, png_bytep data, std::size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

// A width x height all-zero 8-bit RGB PNG. libpng aborts on a write error (none is expected).
std::vector<std::uint8_t> ZeroPng(int width, int height) {
  std::vector<std::uint8_t> bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_set_write_fn(png, &bytes, AppendBytes, nullptr);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<png_byte> row(3 * static_cast<std::size_t>(width), 0);
  for (int v = 0; v < height; ++v) png_write_row(png, row.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e6;
}

void AppendU32(std::vector<std::uint8_t>& out, std::uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(value >> shift));
}

void AppendChunk(std::vector<std::uint8_t>& png, const char* type, const std::vector<std::uint8_t>& data) {
  AppendU32(png, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  AppendU32(png,
            static_cast<std::uint32_t>(crc32(0, png.data() + start, static_cast<uInt>(png.size() - start))));
}

// The head's colour header, 2048 x 1500 RGB 8-bit, with one IDAT of `stream_rows` deflated zero
// rows (filter byte and samples): more than the header's 1500, the rest after the image.
std::vector<std::uint8_t> OversizedIdatPng(int stream_rows) {
  constexpr int kWidth = 2048, kHeight = 1500;
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}, header;
  AppendU32(header, kWidth);
  AppendU32(header, kHeight);
  header.insert(header.end(), {8, 2, 0, 0, 0});
  AppendChunk(png, "IHDR", header);
  z_stream stream{};
  deflateInit(&stream, Z_BEST_COMPRESSION);
  std::vector<std::uint8_t> row(1 + 3 * kWidth, 0), data, buffer(1 << 16);
  for (int v = 0; v <= stream_rows; ++v) {
    const bool last = v == stream_rows;
    stream.next_in = row.data();
    stream.avail_in = last ? 0 : static_cast<uInt>(row.size());
    do {
      stream.next_out = buffer.data();
      stream.avail_out = static_cast<uInt>(buffer.size());
      deflate(&stream, last ? Z_FINISH : Z_NO_FLUSH);
      data.insert(data.end(), buffer.data(), buffer.data() + (buffer.size() - stream.avail_out));
    } while (stream.avail_out == 0);
  }
  deflateEnd(&stream);
  AppendChunk(png, "IDAT", data);
  AppendChunk(png, "IEND", {});
  return png;
}

int OversizedIdat(int stream_rows) {
  const std::vector<std::uint8_t> png = OversizedIdatPng(stream_rows);
  std::string outcome;
  const double cpu_before_s = CpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  try {
    rivet::core::DecodeFrame(png);
    outcome = "accepted";
  } catch (const std::exception& error) {
    outcome = std::string("refused: ") + error.what();
  }
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("oversized IDAT: 2048 x 1500 RGB declared, %d rows deflated, %zu bytes of PNG\n", stream_rows,
              png.size());
  std::printf("outcome: %s\n", outcome.c_str());
  std::printf("decode CPU time: %.1f ms (wall %.1f ms)\n", 1000.0 * (CpuSeconds() - cpu_before_s), wall_ms);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "--oversized-idat") return OversizedIdat(std::atoi(argv[2]));
  const int width = argc > 2 ? std::atoi(argv[1]) : 16000;
  const int height = argc > 2 ? std::atoi(argv[2]) : 16000;
  const std::vector<std::uint8_t> png = ZeroPng(width, height);
  const double rss_before_mib = PeakRssMib();
  std::string outcome;
  const auto start = std::chrono::steady_clock::now();
  try {
    const rivet::core::ColourFrame frame = rivet::core::DecodeFrame(png);
    outcome =
        "accepted (" + std::to_string(frame.width_px()) + " x " + std::to_string(frame.height_px()) + ")";
  } catch (const rivet::core::InvalidInputError& error) {
    outcome = std::string("refused, InvalidInputError: ") + error.what();
  } catch (const std::exception& error) {
    outcome = std::string("failed, other exception: ") + error.what();
  }
  const double decode_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("bomb: %d x %d px declared, %zu bytes of PNG\n", width, height, png.size());
  std::printf("outcome: %s\n", outcome.c_str());
  std::printf("decode wall time: %.1f ms\n", decode_ms);
  std::printf("peak RSS: %.1f MiB before the decode, %.1f MiB after\n", rss_before_mib, PeakRssMib());
  return 0;
}
