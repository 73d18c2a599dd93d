#include <base/hdf5_file.h>

#include <base/input_error.h>

#include <hdf5.h>

#include <algorithm>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <type_traits>

namespace base
{
  namespace
  {
    static_assert(sizeof(hid_t) == sizeof(std::int64_t), "hid_t is stored as std::int64_t");

    template <typename T>
    hid_t native_type();

    template <>
    hid_t native_type<double>()
    {
      return H5T_NATIVE_DOUBLE;
    }

    template <>
    hid_t native_type<std::int64_t>()
    {
      return H5T_NATIVE_INT64;
    }

    /// Owns an HDF5 identifier and closes it with the matching function.
    class Handle
    {
    public:
      Handle(hid_t id, herr_t (*close)(hid_t), const std::string &what)
          : id(id)
          , close(close)
      {
        if (id < 0)
          throw std::runtime_error(what);
      }
      ~Handle() { close(id); }
      Handle(const Handle &) = delete;
      Handle &operator=(const Handle &) = delete;
      operator hid_t() const { return id; }

    private:
      hid_t id;
      herr_t (*close)(hid_t);
    };

    void check(herr_t status, const std::string &what)
    {
      if (status < 0)
        throw std::runtime_error(what);
    }

    /// The library's own error stack goes to stderr by default; this project
    /// reports errors through exceptions instead.
    void silence_hdf5_error_stack()
    {
      static const bool silenced = [] {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return true;
      }();
      (void)silenced;
    }

    /// A file that HDF5 (1.10) fails to flush, a full disk, stays in its table
    /// of open files even after H5Fclose, pointing at memory already freed;
    /// the library's shutdown at exit (or at MPI_Finalize, where it was
    /// started after MPI) then closes it again and crashes, instead of the
    /// program ending with its error message. So the library starts at load
    /// time, before MPI, without a shutdown at exit: every file of this
    /// project is closed by its reader or writer, so the shutdown has nothing
    /// to do but free memory.
    const bool hdf5_started_without_shutdown = [] {
      H5dont_atexit();
      H5open();
      return true;
    }();

    /// What a write that failed says: the file and the space left beside it,
    /// as a full disk is the usual cause.
    std::string write_failure(const std::string &what, const std::filesystem::path &file)
    {
      std::error_code error;
      const auto space = std::filesystem::space(file.parent_path(), error);
      if (error)
        return what;
      return what + " (" + std::to_string(space.available / 1024) + " KiB free on its file system)";
    }

    std::string describe(const std::filesystem::path &path, const std::string &name)
    {
      return path.string() + ":" + name;
    }

    template <typename T>
    constexpr char type_tag = std::is_floating_point_v<T> ? 'd' : 'i';

    /// One dataset's part of the file's checksum (Hdf5Reader::checksum).
    template <typename T>
    std::uint64_t dataset_checksum(const std::string &name, const std::vector<T> &values)
    {
      std::uint64_t hash = fnv1a_64(name.data(), name.size());
      hash = fnv1a_64(&type_tag<T>, 1, hash);
      const std::uint64_t n = values.size();
      hash = fnv1a_64(&n, sizeof n, hash);
      return fnv1a_64(values.data(), values.size() * sizeof(T), hash);
    }

    /// The file's checksum from its datasets', by name.
    std::uint64_t combined_checksum(const std::map<std::string, std::uint64_t> &datasets)
    {
      std::uint64_t hash = fnv1a_64(nullptr, 0);
      for (const auto &[name, checksum] : datasets)
        hash = fnv1a_64(&checksum, sizeof checksum, hash);
      return hash;
    }

    /// A dataset's name without a leading '/', as H5Lvisit gives it.
    std::string relative_name(const std::string &name)
    {
      return !name.empty() && name[0] == '/' ? name.substr(1) : name;
    }
  } // namespace

  std::uint64_t fnv1a_64(const void *data, std::size_t size, std::uint64_t hash)
  {
    const auto *bytes = static_cast<const unsigned char *>(data);
    for (std::size_t i = 0; i < size; ++i)
      {
        hash ^= bytes[i];
        hash *= 0x100000001b3ULL;
      }
    return hash;
  }

  Hdf5Writer::Hdf5Writer(const std::filesystem::path &path)
      : file(path)
  {
    silence_hdf5_error_stack();
    (void)hdf5_started_without_shutdown;
    // Closing the file closes whatever is still open in it, so that an error
    // half-way through a write leaves no identifier open.
    Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate");
    check(H5Pset_fclose_degree(access, H5F_CLOSE_STRONG), "H5Pset_fclose_degree");
    handle = H5Fcreate(file.temporary_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    if (handle < 0)
      throw std::runtime_error("cannot create HDF5 file " + file.temporary_path().string());
  }

  Hdf5Writer::~Hdf5Writer()
  {
    close();
  }

  void Hdf5Writer::close()
  {
    if (handle >= 0)
      H5Fclose(handle);
    handle = -1;
  }

  template <typename T>
  void Hdf5Writer::write(const std::string &name, const std::vector<T> &values,
                         const std::vector<std::size_t> &shape)
  {
    const std::string where = describe(file.final_path(), name);
    std::vector<hsize_t> dims(shape.begin(), shape.end());
    if (dims.empty())
      dims.push_back(values.size());
    const hsize_t n_values =
        std::accumulate(dims.begin(), dims.end(), hsize_t(1), std::multiplies<hsize_t>());
    if (n_values != values.size())
      throw std::invalid_argument("dataset " + where + ": shape holds " + std::to_string(n_values) +
                                  " values, given " + std::to_string(values.size()));

    Handle link_properties(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "H5Pcreate");
    check(H5Pset_create_intermediate_group(link_properties, 1), "H5Pset_create_intermediate_group");
    Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                 "cannot create dataspace for " + where);
    // No modification times in the file: the same contents give the same bytes.
    Handle dataset_properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate");
    check(H5Pset_obj_track_times(dataset_properties, 0), "H5Pset_obj_track_times");
    // Large datasets (fields that are zero outside the bed) are stored in
    // chunks of at most 2^20 values, shuffled and deflated.
    if (n_values >= 4096 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0)
      {
        std::vector<hsize_t> chunk = dims;
        while (std::accumulate(chunk.begin(), chunk.end(), hsize_t(1), std::multiplies<hsize_t>()) >
                   (hsize_t(1) << 20) &&
               chunk[0] > 1)
          chunk[0] = (chunk[0] + 1) / 2;
        check(H5Pset_chunk(dataset_properties, static_cast<int>(chunk.size()), chunk.data()),
              "H5Pset_chunk");
        check(H5Pset_shuffle(dataset_properties), "H5Pset_shuffle");
        check(H5Pset_deflate(dataset_properties, 4), "H5Pset_deflate");
      }
    Handle dataset(H5Dcreate2(handle, name.c_str(), native_type<T>(), space, link_properties,
                              dataset_properties, H5P_DEFAULT),
                   H5Dclose, "cannot create dataset " + where);
    if (H5Dwrite(dataset, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
      throw std::runtime_error(
          write_failure("cannot write dataset " + where, file.temporary_path()));
    dataset_checksums[relative_name(name)] = dataset_checksum(relative_name(name), values);
  }

  std::uint64_t Hdf5Writer::checksum() const
  {
    return combined_checksum(dataset_checksums);
  }

  template <typename T>
  void Hdf5Writer::write_attribute(const std::string &object, const std::string &name,
                                   const T &value)
  {
    const std::string where = describe(file.final_path(), object) + "@" + name;
    Handle target(H5Oopen(handle, object.c_str(), H5P_DEFAULT), H5Oclose,
                  "cannot open " + describe(file.final_path(), object));
    if constexpr (std::is_same_v<T, std::string>)
      {
        Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
        check(H5Tset_size(type, std::max<std::size_t>(value.size(), 1)), "H5Tset_size");
        Handle space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
        Handle attribute(H5Acreate2(target, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                         H5Aclose, "cannot create attribute " + where);
        check(H5Awrite(attribute, type, value.c_str()), "cannot write attribute " + where);
      }
    else
      {
        Handle space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
        Handle attribute(
            H5Acreate2(target, name.c_str(), native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT),
            H5Aclose, "cannot create attribute " + where);
        check(H5Awrite(attribute, native_type<T>(), &value), "cannot write attribute " + where);
      }
  }

  void Hdf5Writer::commit()
  {
    const std::string name = file.temporary_path().string();
    if (H5Fflush(handle, H5F_SCOPE_GLOBAL) < 0)
      throw std::runtime_error(write_failure("cannot flush " + name, file.temporary_path()));
    const herr_t closed = H5Fclose(handle);
    handle = -1;
    if (closed < 0)
      throw std::runtime_error(write_failure("cannot close " + name, file.temporary_path()));
    file.commit();
  }

  Hdf5Reader::Hdf5Reader(const std::filesystem::path &path)
      : path(path)
  {
    silence_hdf5_error_stack();
    (void)hdf5_started_without_shutdown;
    if (!std::filesystem::exists(path))
      throw InputError("HDF5 file " + path.string() + " does not exist");
    handle = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (handle < 0)
      throw InputError("cannot open " + path.string() + " as HDF5 (truncated or not an HDF5 file)");
  }

  Hdf5Reader::~Hdf5Reader()
  {
    H5Fclose(handle);
  }

  bool Hdf5Reader::exists(const std::string &name) const
  {
    // H5Lexists needs each group on the way to exist: check them one by one.
    std::size_t end = name.find('/', 1);
    while (true)
      {
        const std::string prefix = name.substr(0, end);
        if (!prefix.empty() && prefix != "/" && H5Lexists(handle, prefix.c_str(), H5P_DEFAULT) <= 0)
          return false;
        if (end == std::string::npos)
          return true;
        end = name.find('/', end + 1);
      }
  }

  std::vector<std::size_t> Hdf5Reader::shape(const std::string &name) const
  {
    const std::string where = describe(path, name);
    if (!exists(name))
      throw InputError("dataset " + where + " does not exist");
    Handle dataset(H5Dopen2(handle, name.c_str(), H5P_DEFAULT), H5Dclose,
                   "cannot open dataset " + where);
    Handle space(H5Dget_space(dataset), H5Sclose, "H5Dget_space");
    std::vector<hsize_t> dims(std::max(H5Sget_simple_extent_ndims(space), 0));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    return std::vector<std::size_t>(dims.begin(), dims.end());
  }

  template <typename T>
  Hdf5Dataset<T> Hdf5Reader::read(const std::string &name) const
  {
    const std::string where = describe(path, name);
    if (!exists(name))
      throw InputError("dataset " + where + " does not exist");
    Handle dataset(H5Dopen2(handle, name.c_str(), H5P_DEFAULT), H5Dclose,
                   "cannot open dataset " + where);
    Handle stored_type(H5Dget_type(dataset), H5Tclose, "H5Dget_type");
    const H5T_class_t expected = std::is_floating_point_v<T> ? H5T_FLOAT : H5T_INTEGER;
    if (H5Tget_class(stored_type) != expected)
      throw InputError("dataset " + where + " does not hold " +
                       (std::is_floating_point_v<T> ? "floating-point" : "integer") + " values");
    Handle space(H5Dget_space(dataset), H5Sclose, "H5Dget_space");
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> dims(std::max(rank, 0));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);

    Hdf5Dataset<T> result;
    result.shape.assign(dims.begin(), dims.end());
    result.values.resize(
        std::accumulate(dims.begin(), dims.end(), std::size_t(1), std::multiplies<std::size_t>()));
    if (H5Dread(dataset, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, result.values.data()) < 0)
      throw InputError("cannot read dataset " + where + " (a damaged file)");
    return result;
  }

  template <typename T>
  T Hdf5Reader::read_attribute(const std::string &object, const std::string &name) const
  {
    const std::string where = describe(path, object) + "@" + name;
    Handle target(H5Oopen(handle, object.c_str(), H5P_DEFAULT), H5Oclose,
                  "cannot open " + describe(path, object));
    if (H5Aexists(target, name.c_str()) <= 0)
      throw InputError("attribute " + where + " does not exist");
    Handle attribute(H5Aopen(target, name.c_str(), H5P_DEFAULT), H5Aclose,
                     "cannot open attribute " + where);
    Handle stored_type(H5Aget_type(attribute), H5Tclose, "H5Aget_type");
    if constexpr (std::is_same_v<T, std::string>)
      {
        if (H5Tget_class(stored_type) != H5T_STRING)
          throw InputError("attribute " + where + " is not a string");
        std::string value(H5Tget_size(stored_type), '\0');
        check(H5Aread(attribute, stored_type, value.data()), "cannot read attribute " + where);
        value.resize(value.find_last_not_of('\0') + 1);
        return value;
      }
    else
      {
        const H5T_class_t expected = std::is_floating_point_v<T> ? H5T_FLOAT : H5T_INTEGER;
        if (H5Tget_class(stored_type) != expected)
          throw InputError("attribute " + where + " has another type");
        T value{};
        check(H5Aread(attribute, native_type<T>(), &value), "cannot read attribute " + where);
        return value;
      }
  }

  std::uint64_t Hdf5Reader::checksum() const
  {
    std::vector<std::string> names;
    auto collect = [](hid_t group, const char *name, const H5L_info_t *info, void *data) -> herr_t {
      if (info->type != H5L_TYPE_HARD)
        return 0;
      const hid_t object = H5Oopen(group, name, H5P_DEFAULT);
      if (object < 0)
        return -1;
      if (H5Iget_type(object) == H5I_DATASET)
        static_cast<std::vector<std::string> *>(data)->push_back(name);
      H5Oclose(object);
      return 0;
    };
    check(H5Lvisit(handle, H5_INDEX_NAME, H5_ITER_INC, collect, &names),
          "cannot list the datasets of " + path.string());
    std::map<std::string, std::uint64_t> datasets;
    for (const std::string &name : names)
      {
        Handle dataset(H5Dopen2(handle, name.c_str(), H5P_DEFAULT), H5Dclose,
                       "cannot open dataset " + describe(path, name));
        Handle type(H5Dget_type(dataset), H5Tclose, "H5Dget_type");
        datasets[name] = H5Tget_class(type) == H5T_FLOAT
                             ? dataset_checksum(name, read<double>(name).values)
                             : dataset_checksum(name, read<std::int64_t>(name).values);
      }
    return combined_checksum(datasets);
  }

  template void Hdf5Writer::write(const std::string &, const std::vector<double> &,
                                  const std::vector<std::size_t> &);
  template void Hdf5Writer::write(const std::string &, const std::vector<std::int64_t> &,
                                  const std::vector<std::size_t> &);
  template void Hdf5Writer::write_attribute(const std::string &, const std::string &,
                                            const double &);
  template void Hdf5Writer::write_attribute(const std::string &, const std::string &,
                                            const std::int64_t &);
  template void Hdf5Writer::write_attribute(const std::string &, const std::string &,
                                            const std::string &);
  template Hdf5Dataset<double> Hdf5Reader::read(const std::string &) const;
  template Hdf5Dataset<std::int64_t> Hdf5Reader::read(const std::string &) const;
  template double Hdf5Reader::read_attribute(const std::string &, const std::string &) const;
  template std::int64_t Hdf5Reader::read_attribute(const std::string &, const std::string &) const;
  template std::string Hdf5Reader::read_attribute(const std::string &, const std::string &) const;
} // namespace base
