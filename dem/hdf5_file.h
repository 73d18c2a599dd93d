#pragma once

#include <dem/atomic_file.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dem
{
  /// A dataset as read back: the values in row-major order and the extent of
  /// each dimension.
  template <typename T>
  struct Hdf5Dataset
  {
    std::vector<T> values;
    std::vector<std::size_t> shape;
  };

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

    /// Closes the file and moves it to its final path.
    void commit();

  private:
    void close();

    AtomicFile file;
    std::int64_t handle;
  };

  /// Reads datasets and attributes of an HDF5 file. Every error (missing file,
  /// missing dataset, wrong element type) is a std::runtime_error naming the
  /// file and the object.
  class Hdf5Reader
  {
  public:
    explicit Hdf5Reader(const std::filesystem::path &path);
    ~Hdf5Reader();

    Hdf5Reader(const Hdf5Reader &) = delete;
    Hdf5Reader &operator=(const Hdf5Reader &) = delete;

    bool exists(const std::string &name) const;

    template <typename T>
    Hdf5Dataset<T> read(const std::string &name) const;

    template <typename T>
    T read_attribute(const std::string &object, const std::string &name) const;

  private:
    std::filesystem::path path;
    std::int64_t handle;
  };
} // namespace dem
