#include "io/hdf5_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <functional>
#include <limits>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "io/object_file.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::FileBytes;
using testing::ScratchDir;

TEST(H5File, RoundTripsTypedDatasets) {
  ScratchDir dir("h5");
  const auto path = dir / "a.h5";
  std::vector<double> doubles{1.5, -2.25, 3.0, 4.0, 5.0, 6.0};
  std::vector<float> floats{1.f, 2.f, 3.f};
  std::vector<int8_t> bytes{-1, 0, 1, 127};
  std::vector<int64_t> longs{1ll << 40, -3};
  {
    H5File file(path, H5File::Mode::kCreate);
    file.Write("group/doubles", doubles, {2, 3});
    file.Write("floats", floats, {3}, DatasetOptions{0, 0});
    file.Write("deep/er/bytes", bytes, {4});
    file.Write("longs", longs, {2});
    file.WriteScalar("scalar", 42.0);
    file.WriteString("text", "meshes/Mug/abc.obj");
    file.SetAttribute("", "schema", std::string("test"));
    file.SetAttribute("group", "count", int64_t{7});
    file.SetAttribute("group/doubles", "scale", 0.5);
  }
  H5File file(path, H5File::Mode::kRead);
  Shape shape;
  EXPECT_EQ(file.Read<double>("group/doubles", &shape), doubles);
  EXPECT_EQ(shape, (Shape{2, 3}));
  EXPECT_EQ(file.Read<float>("floats"), floats);
  EXPECT_EQ(file.Read<int8_t>("deep/er/bytes"), bytes);
  EXPECT_EQ(file.Read<int64_t>("longs"), longs);
  EXPECT_EQ(file.Read<double>("longs")[1], -3.0);  // converts on read
  EXPECT_EQ(file.ReadScalar<double>("scalar"), 42.0);
  EXPECT_EQ(file.ReadString("text"), "meshes/Mug/abc.obj");
  EXPECT_EQ(file.GetStringAttribute("", "schema"), "test");
  EXPECT_EQ(file.GetIntAttribute("group", "count"), 7);
  EXPECT_EQ(file.GetDoubleAttribute("group/doubles", "scale"), 0.5);
  EXPECT_TRUE(file.Exists("deep/er"));
  EXPECT_FALSE(file.Exists("deep/not/here"));
  EXPECT_FALSE(file.IsDataset("deep"));
  EXPECT_EQ(file.List("/"), (std::vector<std::string>{"deep", "floats", "group", "longs", "scalar", "text"}));
}

TEST(H5File, AppendGrowsChunkedDatasets) {
  ScratchDir dir("h5_append");
  const auto path = dir / "append.h5";
  {
    H5File file(path, H5File::Mode::kCreate);
    file.CreateAppendable<float>("rows", {3}, DatasetOptions{4, 2});
    const float first[6] = {1, 2, 3, 4, 5, 6};
    const float second[3] = {7, 8, 9};
    file.Append("rows", first, 2);
    file.Append("rows", second, 1);
  }
  H5File file(path, H5File::Mode::kRead);
  Shape shape;
  EXPECT_EQ(file.Read<float>("rows", &shape), (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(shape, (Shape{3, 3}));
}

TEST(H5File, ReadRowsIsTheSliceOfTheWholeDataset) {
  ScratchDir dir("h5_rows");
  const auto path = dir.path() / "rows.h5";
  std::vector<float> values(7 * 3);
  for (size_t i = 0; i < values.size(); ++i) values[i] = 0.5f * float(i);
  {
    H5File file(path, H5File::Mode::kCreate);
    file.Write("a/b", values, {7, 3}, DatasetOptions{4, 2});
  }
  const H5File file(path, H5File::Mode::kRead);
  EXPECT_EQ(file.ReadRows<float>("a/b", 2, 4), std::vector<float>(values.begin() + 6, values.begin() + 18));
  EXPECT_EQ(file.ReadRows<double>("a/b", 7, 0).size(), 0u);
  try {
    file.ReadRows<float>("a/b", 5, 3);
    FAIL() << "rows beyond the dataset were read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rows.h5: dataset 'a/b' of shape (7, 3) has no rows 5..8"), std::string::npos)
        << e.what();
  }
}

TEST(H5File, SameContentGivesSameBytes) {
  ScratchDir dir("h5_bytes");
  auto write = [&](const std::string& name) {
    H5File file(dir / name, H5File::Mode::kCreate);
    std::vector<double> values(10000);
    for (size_t i = 0; i < values.size(); ++i) values[i] = 0.001 * double(i);
    file.Write("a/b", values, {100, 100});
    file.SetAttribute("", "schema", std::string("x"));
  };
  write("one.h5");
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // a timestamp would differ now
  write("two.h5");
  EXPECT_EQ(FileBytes(dir / "one.h5"), FileBytes(dir / "two.h5"));
}

TEST(H5File, ErrorsNameTheFileAndDataset) {
  ScratchDir dir("h5_errors");
  try {
    H5File missing(dir / "missing.h5", H5File::Mode::kRead);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5"), std::string::npos);
  }
  {
    H5File file(dir / "ok.h5", H5File::Mode::kCreate);
    file.WriteScalar("x", 1.0);
  }
  H5File file(dir / "ok.h5", H5File::Mode::kRead);
  try {
    file.Read<double>("grasps/transforms");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ok.h5"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("grasps/transforms"), std::string::npos);
  }
  std::filesystem::copy_file(dir / "ok.h5", dir / "cut.h5");
  std::filesystem::resize_file(dir / "cut.h5", 100);
  try {
    H5File cut(dir / "cut.h5", H5File::Mode::kRead);
    cut.ReadScalar<double>("x");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.h5"), std::string::npos);
  }
}

TEST(ObjectFile, RoundTripsAndChecksTheSchema) {
  ScratchDir dir("object_file");
  ObjectRecord record;
  record.object_id = "Mug_x_0.1";
  record.category = "Mug";
  record.source = "acronym";
  record.scale = 0.1;
  record.mass_kg = 0.3;
  record.mesh.vertices = Vertices::Random(4, 3);
  record.mesh.faces.resize(4, 3);
  record.mesh.faces << 0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2;
  record.properties = ComputeProperties(record.mesh);
  record.mesh_from_object.translation() = Eigen::Vector3d(1, 2, 3);
  record.object_from_grasp = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1))};
  record.source_labels = {1, 0};
  WriteObjectFile(dir / "o.h5", record);
  const ObjectRecord back = ReadObjectFile(dir / "o.h5");
  EXPECT_EQ(back.object_id, record.object_id);
  EXPECT_EQ(back.mesh.vertices, record.mesh.vertices);
  EXPECT_EQ(back.mesh.faces, record.mesh.faces);
  EXPECT_EQ(back.mesh_from_object.matrix(), record.mesh_from_object.matrix());
  ASSERT_EQ(back.object_from_grasp.size(), 2u);
  EXPECT_EQ(back.object_from_grasp[1].matrix(), record.object_from_grasp[1].matrix());
  EXPECT_EQ(back.source_labels, record.source_labels);
  EXPECT_EQ(back.properties.topology.watertight(), record.properties.topology.watertight());

  {
    H5File other(dir / "other.h5", H5File::Mode::kCreate);
    other.SetAttribute("", "schema", std::string("ngdf.something_else"));
    other.SetAttribute("", "schema_version", int64_t{1});
  }
  EXPECT_THROW(ReadObjectFile(dir / "other.h5"), InputError);
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

// Issue 24, 5: a write that the file system refuses (here the file-size limit, as a full disk
// refuses) ends as an error naming the file, never a crash, and leaves no target behind. Run in
// a child process so that the limit stays there.
TEST(H5File, AFailedWriteIsAnErrorNamingTheFileNotACrash) {
  testing::ScratchDir dir("hdf5_full");
  const std::filesystem::path target = dir / "big.h5";
  const pid_t child = ::fork();
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // a write past the limit then fails with EFBIG
    rlimit limit{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    int code = 1;  // 1: no error at all
    try {
      CommitFileAtomic(target, [&](const std::filesystem::path& temporary) {
        H5File file(temporary, H5File::Mode::kCreate);
        std::vector<double> rows(1 << 20);  // 8 MB that do not compress
        for (size_t i = 0; i < rows.size(); ++i) rows[i] = double(i * 2654435761u % 1000003) / 7.0;
        file.Write("rows", rows, {uint64_t(rows.size())});
        file.Close();
      });
    } catch (const Error& e) {
      code = std::string(e.what()).find("big.h5") != std::string::npos ? 0 : 2;
    }
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the writer died of signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: no error, 2: an error that does not name the file";
  EXPECT_FALSE(std::filesystem::exists(target));
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

// Issue 24, 8: a corrupt shape cannot wrap the element count around to a small buffer (the read
// is then refused as over 64 GiB, naming the file and dataset).
TEST(H5File, ElementCountsSaturateInsteadOfWrapping) {
  EXPECT_EQ(ElementCount({uint64_t(1) << 40, uint64_t(1) << 40}), std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(ElementCount({3, 0, uint64_t(1) << 63}), 0u);
  EXPECT_EQ(ElementCount({2000, 4, 4}), 32000u);
}

}  // namespace
TEST(H5File, AnArrayAttributeReadAsOneValueIsRefused) {
  ScratchDir dir("h5_array_attribute");
  const auto path = dir / "a.h5";
  {  // a crafted file: "tip_offset_m" holds ten doubles, "schema" two strings
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t ten = 10, two = 2;
    const hid_t space = H5Screate_simple(1, &ten, nullptr), space2 = H5Screate_simple(1, &two, nullptr);
    const std::vector<double> values(10, 0.1);
    const hid_t attribute = H5Acreate2(file, "tip_offset_m", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attribute, H5T_NATIVE_DOUBLE, values.data());
    H5Aclose(attribute);
    const hid_t text = H5Tcopy(H5T_C_S1);
    H5Tset_size(text, H5T_VARIABLE);
    const char* strings[2] = {"ngdf.model", "ngdf.model"};
    const hid_t schema = H5Acreate2(file, "schema", text, space2, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(schema, text, strings);
    H5Aclose(schema);
    H5Tclose(text);
    H5Sclose(space);
    H5Sclose(space2);
    H5Fclose(file);
  }
  const H5File file(path, H5File::Mode::kRead);
  for (const auto& [key, read] : std::vector<std::pair<std::string, std::function<void()>>>{
           {"tip_offset_m", [&] { (void)file.GetDoubleAttribute("", "tip_offset_m"); }},
           {"tip_offset_m", [&] { (void)file.GetIntAttribute("", "tip_offset_m"); }},
           {"schema", [&] { (void)file.GetStringAttribute("", "schema"); }}}) {
    try {
      read();
      ADD_FAILURE() << key << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("attribute '" + key + "' holds"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(file.AttributeType("", "tip_offset_m").type_class, ElementType::Class::kFloat);
  EXPECT_EQ(file.AttributeType("", "schema").type_class, ElementType::Class::kString);
}

TEST(H5File, AnUntrustedReadRunsFirstInAChildWhoseCrashIsTheFilesError) {
  if (!ForkedChildrenAreSafe("NGDF_HDF5_PROBE_FORK")) GTEST_SKIP() << "forked children are off in this build";
  ScratchDir dir("h5_untrusted");
  const auto path = dir / "outside.h5";
  {
    H5File file(path, H5File::Mode::kCreate);
    file.Write("values", std::vector<double>{1, 2, 3}, {3});
  }
  // A reader that crashes in the child (as libhdf5 does on some crafted files): the crash is an
  // InputError naming the file, and this process never runs the reader.
  int runs_here = 0;
  const pid_t parent = ::getpid();
  try {
    ReadUntrustedHdf5(path, [&] {
      if (::getpid() != parent) std::raise(SIGSEGV);
      ++runs_here;
    });
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside.h5: libhdf5 crashed reading this file"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(runs_here, 0);
  // A reader that hangs in the child is killed at the bound.
  EXPECT_THROW(ReadUntrustedHdf5(
                   path,
                   [&] {
                     if (::getpid() != parent) std::this_thread::sleep_for(std::chrono::seconds(30));
                   },
                   1),
               InputError);
  // A reader's own error is reported by the run here, with its own message.
  try {
    ReadUntrustedHdf5(path, [&] { return H5File(path, H5File::Mode::kRead).Read<double>("missing"); });
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
  // A good file reads, once in the child and once here.
  const auto values = ReadUntrustedHdf5(path, [&] { return H5File(path, H5File::Mode::kRead).Read<double>("values"); });
  EXPECT_EQ(values, (std::vector<double>{1, 2, 3}));
}

}  // namespace ngdf
