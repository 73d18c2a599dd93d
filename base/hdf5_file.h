#pragma once

#include <base/atomic_file.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace base
{
  /// A dataset as read back: the values in row-major order and the extent of
  /// each dimension.
  template <typename T>
  struct Hdf5Dataset
  {
    std::vector<T> values;
    std::vector<std::size_t> shape;
  };

  /// FNV-1a, 64 bits, of @p size bytes at @p data, continuing from @p hash.
  std::uint64_t fnv1a_64(const void *data, std::size_t size,
                         std::uint64_t hash = 0xcbf29ce484222325ULL);

  /// Writes named datasets and attributes to a new HDF5 file that replaces the
  /// file at the given path only on commit() (see AtomicFile): a run that dies
  /// while writing leaves the previous file intact.
  ///
  /// Names are paths ("particles/position"); the groups on the way are created
  /// as needed. Element types: double and std::int64_t. Datasets of 4096
  /// values or more are stored shuffled and deflated (fields are mostly
  /// zero outside the bed).
  class Hdf5Writer
  {
  public:
    explicit Hdf5Writer(const std::filesystem::path &path);
    ~Hdf5Writer();

    Hdf5Writer(const Hdf5Writer &) = delete;
    Hdf5Writer &operator=(const Hdf5Writer &) = delete;

    /// Writes @p values with the given @p shape; an empty shape means one
    /// dimension holding all values. The product of @p shape must equal the
    /// number of values.
    template <typename T>
    void write(const std::string &name, const std::vector<T> &values,
               const std::vector<std::size_t> &shape = {});

    /// Attaches an attribute to an existing group or dataset ("/" is the file).
    template <typename T>
    void write_attribute(const std::string &object, const std::string &name, const T &value);

    /// The checksum of every dataset written so far (Hdf5Reader::checksum).
    std::uint64_t checksum() const;

    /// Closes the file and moves it to its final path.
    void commit();

  private:
    void close();

    AtomicFile file;
    std::int64_t handle;
    std::map<std::string, std::uint64_t> dataset_checksums; ///< by name
  };

  /// Reads datasets and attributes of an HDF5 file. Every error of the file's
  /// (missing file, a file cut short or not HDF5, missing dataset, wrong
  /// element type, unreadable values) is an InputError naming the file and
  /// the object: the files read are the user's input (--from, --resume),
  /// and this project writes its own atomically, never half.
  class Hdf5Reader
  {
  public:
    explicit Hdf5Reader(const std::filesystem::path &path);
    ~Hdf5Reader();

    Hdf5Reader(const Hdf5Reader &) = delete;
    Hdf5Reader &operator=(const Hdf5Reader &) = delete;

    bool exists(const std::string &name) const;

    /// The extent of each dimension of dataset @p name, without reading it.
    std::vector<std::size_t> shape(const std::string &name) const;

    template <typename T>
    Hdf5Dataset<T> read(const std::string &name) const;

    template <typename T>
    T read_attribute(const std::string &object, const std::string &name) const;

    /// The checksum of the file's datasets, attributes left out: FNV-1a 64
    /// over the datasets in the order of their names, each as its name, its
    /// element type ('d' double, 'i' int64), its number of values (8 bytes)
    /// and the values' bytes; then over the datasets' checksums in that order.
    /// A file whose stored values were changed gives another.
    std::uint64_t checksum() const;

  private:
    std::filesystem::path path;
    std::int64_t handle;
  };
} // namespace base
