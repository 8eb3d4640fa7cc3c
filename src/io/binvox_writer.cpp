// The dense grid as a binvox 1 file (Patrick Min's format), read by octomap's binvox2bt.

#include <algorithm>
#include <cstdint>

#include "map_builder/io/map_files.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
/// Run-length pairs of the binvox data section: (value, count) with 1 <= count <= 255, into any
/// byte sink with push_back(char).
template <class Out>
class RunLengthEncoder
{
public:
  explicit RunLengthEncoder(Out& out) : out_(out) {}
  void add(std::uint8_t value, std::uint64_t count)
  {
    if (count == 0)
      return;
    if (value != value_)
      flush();
    value_ = value;
    count_ += count;
  }
  void flush()
  {
    while (count_ > 0)
    {
      const std::uint64_t run = std::min<std::uint64_t>(count_, 255);
      out_.push_back(char(value_));
      out_.push_back(char(run));
      count_ -= run;
    }
  }

private:
  Out& out_;
  std::uint8_t value_ = 0;
  std::uint64_t count_ = 0;
};

/// Bytes gathered into pieces of a fixed size before they go to the file (many small writes).
class BufferedSink
{
public:
  explicit BufferedSink(AtomicFile& file, std::size_t capacity = std::size_t(1) << 20) : file_(file)
  {
    buffer_.reserve(capacity);
  }
  void push_back(char byte)
  {
    if (buffer_.size() == buffer_.capacity())
      flush();
    buffer_.push_back(byte);
  }
  void flush()
  {
    file_.write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

private:
  AtomicFile& file_;
  std::string buffer_;
};
}  // namespace

int binvoxDimension(const GridSpec& spec)
{
  return std::max({ spec.nx(), spec.ny(), spec.nz() });
}

void writeBinvox(const std::string& path, const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  const int nx = spec.nx(), ny = spec.ny(), nz = spec.nz();
  const int dim = binvoxDimension(spec);
  if (nx < 1 || ny < 1 || nz < 1 || grid.cells().size() != spec.cellCount())
    throw MapBuilderError("cannot write " + path + ": the grid " + spec.toString() + " has " +
                          std::to_string(grid.cells().size()) + " cells");
  if (dim > MAX_BINVOX_DIM)
    throw MapBuilderError("cannot write " + path + ": binvox grids are cubic and the " + std::to_string(nx) + " x " +
                          std::to_string(ny) + " x " + std::to_string(nz) + " grid would need " + std::to_string(dim) +
                          "^3 voxels, more than the limit of " + std::to_string(MAX_BINVOX_DIM) + "^3");
  const Eigen::Vector3d min = gridMin(spec);
  const std::string header = "#binvox 1\ndim " + std::to_string(dim) + " " + std::to_string(dim) + " " +
                             std::to_string(dim) + "\ntranslate " + formatRoundTrip(min.x()) + " " +
                             formatRoundTrip(min.y()) + " " + formatRoundTrip(min.z()) + "\nscale " +
                             formatRoundTrip(double(dim) * spec.grid_size) + "\ndata\n";
  writeFileAtomically(
      path,
      [&](AtomicFile& file)
      {
        file.write(header);
        BufferedSink out(file);
        RunLengthEncoder<BufferedSink> encoder(out);
        const std::uint64_t d = std::uint64_t(dim);
        // binvox runs y fastest, then z, then x, across the grid's x-fastest rows: gather a block of
        // x columns in binvox order first so the grid is read sequentially, not with stride NX.
        constexpr int BLOCK = 64;
        std::vector<std::uint8_t> block;
        const std::uint8_t* cells = grid.cells().data();
        for (int x0 = 0; x0 < nx; x0 += BLOCK)
        {
          const int width = std::min(BLOCK, nx - x0);
          block.resize(std::size_t(width) * std::size_t(ny) * std::size_t(nz));
          for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
            {
              const std::uint8_t* row = cells + cellIndex(spec, x0, j, k);
              for (int b = 0; b < width; ++b)
                block[(std::size_t(b) * std::size_t(nz) + std::size_t(k)) * std::size_t(ny) + std::size_t(j)] = row[b];
            }
          for (int b = 0; b < width; ++b)
          {
            for (int k = 0; k < nz; ++k)
            {
              const std::uint8_t* column =
                  block.data() + (std::size_t(b) * std::size_t(nz) + std::size_t(k)) * std::size_t(ny);
              for (int j = 0; j < ny; ++j)
                encoder.add(column[j] ? 1 : 0, 1);
              encoder.add(0, d - std::uint64_t(ny));
            }
            encoder.add(0, (d - std::uint64_t(nz)) * d);
          }
        }
        encoder.add(0, (d - std::uint64_t(nx)) * d * d);
        encoder.flush();
        out.flush();
      });
}

}  // namespace map_builder::core
