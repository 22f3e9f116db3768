// Meshes: URDF primitives and their exact mass properties, files in every supported
// format (written here, inline) loading to the same box, mesh URIs, and the GLB export.
#include "model/mass_properties.hpp"
#include "model/catalog.hpp"
#include "model/mesh.hpp"
#include "model/visuals.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "support/robots.hpp"
#include "support/scratch.hpp"

namespace appell::model {
namespace {

namespace fs = std::filesystem;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;

constexpr double kTol = 1e-12;
constexpr double kFloatTol = 1e-6;  // files store float32

// ‖a − b‖∞ <= tol · scale, scale = max(‖a‖∞, ‖b‖∞) unless given: relative however small
// the values (inertias here are 1e-6…1e-2 kg·m²); pass a length scale for a zero vector.
::testing::AssertionResult relativelyNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tol,
                                          double scale = 0) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return ::testing::AssertionFailure() << "sizes differ";
  if (scale == 0) scale = std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "difference " << diff << " > " << tol * scale << "\n a = " << a
                                       << "\n b = " << b;
}
::testing::AssertionResult relativelyNear(double a, double b, double tol) {
  return relativelyNear(Eigen::Matrix<double, 1, 1>(a), Eigen::Matrix<double, 1, 1>(b), tol);
}

// Solid box of density 1: I = V/12 diag(y² + z², x² + z², x² + y²).
Matrix3 boxInertia(const Vector3& size) {
  const double v = size.prod();
  const Vector3 sq = size.cwiseAbs2();
  return (v / 12 * Vector3(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y())).asDiagonal();
}

// Exact mass properties (density 1) of a solid whose section at height z is a regular
// n-gon, centred on the z axis, with circumradius linear in z between the given levels:
// the tessellated cylinder (one level pair) and the UV sphere (frusta and two pyramids).
// Section area a ρ², a = (n/2) sin(2π/n); polar moment j ρ⁴, j = n sin(2π/n)(2 + cos(2π/n))/12
// (n triangles (0, p, q): ∫|x|² dA = A(|p|² + |q|² + p·q)/6); for n >= 3 the section's
// second moment is isotropic, so ∫x² dA = j ρ⁴/2. Integrated over z by 3-point
// Gauss–Legendre, exact for these degree-4 polynomials. An independent route from the
// divergence theorem.
struct StackReference {
  double volume = 0, ixx = 0, izz = 0;  // m³, kg·m² (about the origin = centroid)
};
StackReference polygonStack(const std::vector<double>& z, const std::vector<double>& rho, int n) {
  const double angle = 2 * std::numbers::pi / n;
  const double a = n / 2.0 * std::sin(angle);
  const double j = n * std::sin(angle) * (2 + std::cos(angle)) / 12;
  const double node = std::sqrt(3.0 / 5.0);
  const double nodes[3] = {-node, 0, node}, weights[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  StackReference s;
  for (std::size_t k = 0; k + 1 < z.size(); ++k) {
    const double half = (z[k + 1] - z[k]) / 2;  // signed: the sum stays right either way
    for (int g = 0; g < 3; ++g) {
      const double t = (nodes[g] + 1) / 2;
      const double zz = z[k] + (z[k + 1] - z[k]) * t;
      const double r = rho[k] + (rho[k + 1] - rho[k]) * t;
      const double w = std::abs(half) * weights[g];
      s.volume += w * a * r * r;
      s.izz += w * j * std::pow(r, 4);
      s.ixx += w * (j * std::pow(r, 4) / 2 + zz * zz * a * r * r);
    }
  }
  return s;
}

TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& pose) {
  TriangleMesh out = mesh;
  for (auto& v : out.vertices) v = pose * v;
  return out;
}

TriangleMesh flipped(const TriangleMesh& mesh) {
  TriangleMesh out = mesh;
  for (auto& t : out.triangles) std::swap(t[1], t[2]);
  return out;
}

// ---------------------------------------------------------------------------------------
// Primitives and mass properties

TEST(Primitives, BoxMatchesTheSolidBox) {
  const Vector3 size(0.3, 0.5, 0.7);
  const TriangleMesh box = boxMesh(size);
  EXPECT_EQ(box.vertices.size(), 8u);
  EXPECT_EQ(box.triangles.size(), 12u);
  const MeshMassProperties mp = meshMassProperties(box);
  EXPECT_TRUE(mp.closed);
  EXPECT_TRUE(mp.outward);
  EXPECT_TRUE(relativelyNear(mp.volume, 0.105, kTol));
  EXPECT_TRUE(relativelyNear(mp.centroid, Vector3::Zero(), kTol, 0.1));
  // 0.105/12 · diag(0.25 + 0.49, 0.09 + 0.49, 0.09 + 0.25)
  EXPECT_TRUE(relativelyNear(mp.inertia, Vector3(0.006475, 0.005075, 0.002975).asDiagonal().toDenseMatrix(), kTol));
}

TEST(Primitives, CylinderIsTheExactPrismAndNearTheCylinder) {
  const double r = 0.05, length = 0.3;
  const int n = 48;
  const TriangleMesh cylinder = cylinderMesh(r, length, n);
  EXPECT_EQ(cylinder.vertices.size(), 2u * n + 2);
  EXPECT_EQ(cylinder.triangles.size(), 4u * n);
  const MeshMassProperties mp = meshMassProperties(cylinder);
  EXPECT_TRUE(mp.closed);
  EXPECT_TRUE(mp.outward);

  // The 48-gon prism, exactly: V = 0.0023494714599609284 m³.
  const StackReference prism = polygonStack({-length / 2, length / 2}, {r, r}, n);
  EXPECT_TRUE(relativelyNear(prism.volume, 0.0023494714599609284, kTol));
  EXPECT_TRUE(relativelyNear(mp.volume, prism.volume, kTol));
  EXPECT_TRUE(relativelyNear(mp.centroid, Vector3::Zero(), kTol, 0.1));
  EXPECT_TRUE(relativelyNear(mp.inertia, Vector3(prism.ixx, prism.ixx, prism.izz).asDiagonal().toDenseMatrix(), kTol));

  // The round cylinder: V = π r² L, Izz = V r²/2, Ixx = V (3r² + L²)/12. The inscribed
  // prism is smaller by O(θ²), θ = 2π/48: −0.29 % in volume, −0.57 % in Izz, −0.31 % in Ixx.
  const double theta = 2 * std::numbers::pi / n;
  const double volume = std::numbers::pi * r * r * length;
  const double expected[3] = {volume, volume * (3 * r * r + length * length) / 12, volume * r * r / 2};
  const double actual[3] = {mp.volume, mp.inertia(0, 0), mp.inertia(2, 2)};
  for (int i = 0; i < 3; ++i) {
    const double relative = actual[i] / expected[i] - 1;
    EXPECT_LT(relative, 0) << i;
    EXPECT_GT(relative, -theta * theta / 2) << i;
  }
  EXPECT_NEAR(mp.volume / volume - 1, -0.0028533426503631887, 1e-12);
}

TEST(Primitives, SphereIsTheExactStackOfFrustaAndNearTheSphere) {
  const double r = 0.1;
  const int rings = 24, segments = 48;
  const TriangleMesh sphere = sphereMesh(r, rings, segments);
  EXPECT_EQ(sphere.vertices.size(), 2u + (rings - 1) * segments);
  EXPECT_EQ(sphere.triangles.size(), 2u * segments * (rings - 1));
  const MeshMassProperties mp = meshMassProperties(sphere);
  EXPECT_TRUE(mp.closed);
  EXPECT_TRUE(mp.outward);

  // Between two latitude rings the UV sphere is a frustum of a regular 48-gon pyramid
  // (its side quads are planar trapezoids), so polygonStack() is exact for it.
  std::vector<double> z, rho;
  for (int k = 0; k <= rings; ++k) {
    z.push_back(r * std::cos(std::numbers::pi * k / rings));
    rho.push_back(r * std::sin(std::numbers::pi * k / rings));
  }
  rho.front() = rho.back() = 0;
  const StackReference stack = polygonStack(z, rho, segments);
  EXPECT_TRUE(relativelyNear(stack.volume, 0.00415897143634099, 1e-12));
  EXPECT_TRUE(relativelyNear(mp.volume, stack.volume, kTol));
  EXPECT_TRUE(relativelyNear(mp.centroid, Vector3::Zero(), kTol, 0.1));
  EXPECT_TRUE(relativelyNear(mp.inertia, Vector3(stack.ixx, stack.ixx, stack.izz).asDiagonal().toDenseMatrix(), kTol));
  EXPECT_GT(mp.inertia(0, 0), mp.inertia(2, 2));  // flatter at the poles than round

  // The round sphere: V = 4/3 π r³, I = 2/5 V r². Inscribed: −0.71 % in volume,
  // −1.14 % in Ixx, −1.28 % in Izz, within θ² = (2π/48)² = 1.7 %.
  const double theta = 2 * std::numbers::pi / segments;
  const double volume = 4.0 / 3 * std::numbers::pi * std::pow(r, 3);
  const double inertia = 0.4 * volume * r * r;
  for (double relative : {mp.volume / volume - 1, mp.inertia(0, 0) / inertia - 1, mp.inertia(2, 2) / inertia - 1}) {
    EXPECT_LT(relative, 0);
    EXPECT_GT(relative, -theta * theta);
  }
  EXPECT_TRUE(relativelyNear(mp.inertia(2, 2), 1.6541173412536866e-05, 1e-12));
}

TEST(Primitives, RejectNonPositiveSizes) {
  EXPECT_THROW(boxMesh(Vector3(1, 0, 1)), std::invalid_argument);
  EXPECT_THROW(cylinderMesh(-1, 1), std::invalid_argument);
  EXPECT_THROW(cylinderMesh(1, 1, 2), std::invalid_argument);
  EXPECT_THROW(sphereMesh(1, 1, 8), std::invalid_argument);
  EXPECT_THROW(sphereMesh(std::nan(""), 8, 8), std::invalid_argument);
}

TEST(MassProperties, MovedBoxRotatesItsInertiaAndMovesItsCentroid) {
  const Vector3 size(0.3, 0.5, 0.7);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = Vector3(0.3, -0.2, 1.5);
  const MeshMassProperties mp = meshMassProperties(transformed(boxMesh(size), pose));
  EXPECT_TRUE(mp.closed);
  EXPECT_TRUE(mp.outward);
  EXPECT_TRUE(relativelyNear(mp.volume, 0.105, kTol));
  EXPECT_TRUE(relativelyNear(mp.centroid, pose.translation(), kTol));
  const Matrix3 expected = pose.linear() * boxInertia(size) * pose.linear().transpose();
  EXPECT_TRUE(relativelyNear(mp.inertia, expected, kTol));
  EXPECT_GT(std::abs(expected(0, 1)), 1e-4);  // products of inertia really appear
}

TEST(MassProperties, FarFromTheOriginKeepsItsPrecision) {
  // 1 km away, inertia ~1e-3: sums about the origin would lose ~12 digits.
  const Vector3 size(0.3, 0.5, 0.7), offset(1000.25, -2000.5, 1500.125);
  const MeshMassProperties mp = meshMassProperties(transformed(boxMesh(size), Eigen::Isometry3d(Eigen::Translation3d(offset))));
  EXPECT_TRUE(relativelyNear(mp.volume, 0.105, 1e-10));
  EXPECT_TRUE(relativelyNear(mp.centroid, offset, 1e-12));
  EXPECT_TRUE(relativelyNear(mp.inertia, boxInertia(size), 1e-9));
}

TEST(MassProperties, OpenMeshIsReportedAndRejected) {
  TriangleMesh open = boxMesh(Vector3(0.3, 0.5, 0.7));
  open.triangles.pop_back();
  EXPECT_FALSE(meshMassProperties(open).closed);
  try {
    massPropertiesAtDensity(meshMassProperties(open), 1000);
    ADD_FAILURE() << "an open mesh was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
  EXPECT_THROW(massPropertiesWithMass(meshMassProperties(open), 1), std::invalid_argument);

  // One triangle wound the wrong way: every edge is still shared by two triangles, but
  // three of them in the same direction.
  TriangleMesh oneFlipped = boxMesh(Vector3(0.3, 0.5, 0.7));
  std::swap(oneFlipped.triangles[0][1], oneFlipped.triangles[0][2]);
  EXPECT_FALSE(meshMassProperties(oneFlipped).closed);

  // The same triangle twice: its edges are shared by three triangles.
  TriangleMesh doubled = boxMesh(Vector3(0.3, 0.5, 0.7));
  doubled.triangles.push_back(doubled.triangles[0]);
  EXPECT_FALSE(meshMassProperties(doubled).closed);

  EXPECT_FALSE(meshMassProperties(TriangleMesh{}).closed);
  EXPECT_THROW(meshMassProperties(TriangleMesh{{Vector3::Zero()}, {{0, 1, 2}}}), std::invalid_argument);
}

TEST(MassProperties, InsideOutMeshHasNegatedIntegralsAndIsRejected) {
  const Vector3 size(0.3, 0.5, 0.7);
  const Vector3 offset(0.1, 0.2, 0.3);
  const TriangleMesh box = transformed(boxMesh(size), Eigen::Isometry3d(Eigen::Translation3d(offset)));
  const MeshMassProperties mp = meshMassProperties(flipped(box));
  EXPECT_TRUE(mp.closed);
  EXPECT_FALSE(mp.outward);
  EXPECT_TRUE(relativelyNear(mp.volume, -0.105, kTol));
  EXPECT_TRUE(relativelyNear(mp.centroid, offset, kTol));
  EXPECT_TRUE(relativelyNear(mp.inertia, -boxInertia(size), kTol));
  try {
    massPropertiesAtDensity(mp, 1000);
    ADD_FAILURE() << "an inside-out mesh was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inside out"), std::string::npos) << e.what();
  }
  EXPECT_THROW(massPropertiesWithMass(mp, 2), std::invalid_argument);
}

TEST(MassProperties, DensityAndMassGiveTheRigidBody) {
  const Vector3 size(0.3, 0.5, 0.7), offset(0.1, 0.2, 0.3);
  const MeshMassProperties mp =
      meshMassProperties(transformed(boxMesh(size), Eigen::Isometry3d(Eigen::Translation3d(offset))));

  const engine::MassProperties aluminium = massPropertiesAtDensity(mp, 2700);
  EXPECT_TRUE(relativelyNear(aluminium.mass, 283.5, kTol));  // 2700 · 0.105
  EXPECT_TRUE(relativelyNear(aluminium.com, offset, kTol));
  EXPECT_TRUE(relativelyNear(aluminium.inertia, 2700 * boxInertia(size), kTol));

  const engine::MassProperties body = massPropertiesWithMass(mp, 1.5);
  EXPECT_EQ(body.mass, 1.5);
  EXPECT_TRUE(relativelyNear(body.com, offset, kTol));
  // m/12 · diag(y² + z², x² + z², x² + y²) = 0.125 · (0.74, 0.58, 0.34)
  EXPECT_TRUE(relativelyNear(body.inertia, Vector3(0.0925, 0.0725, 0.0425).asDiagonal().toDenseMatrix(), kTol));

  EXPECT_THROW(massPropertiesAtDensity(mp, 0), std::invalid_argument);
  EXPECT_THROW(massPropertiesAtDensity(mp, std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(massPropertiesWithMass(mp, -1), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Files

// The box every file below describes: size (0.25, 0.5, 1) m, centre (0.5, −0.25, 0.125) m
// (asymmetric on purpose, so a swapped or rotated axis shows), values exact in float32.
const Vector3 kFileBoxSize(0.25, 0.5, 1.0);
const Vector3 kFileBoxCentre(0.5, -0.25, 0.125);
// Corner i has coordinate k at its upper value if bit k of i is set.
Vector3 fileBoxCorner(int i) {
  return kFileBoxCentre + 0.5 * Vector3(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1).cwiseProduct(kFileBoxSize);
}
// Faces, counter-clockwise seen from outside, with their outward normals.
constexpr int kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
constexpr int kQuadNormals[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};

void expectFileBox(const TriangleMesh& mesh, double tol, const Vector3& size = kFileBoxSize,
                   const Vector3& centre = kFileBoxCentre) {
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  const MeshMassProperties mp = meshMassProperties(mesh);
  EXPECT_TRUE(mp.closed);
  EXPECT_TRUE(mp.outward);
  EXPECT_TRUE(relativelyNear(mp.volume, size.prod(), tol));
  EXPECT_TRUE(relativelyNear(mp.centroid, centre, tol));
  EXPECT_TRUE(relativelyNear(mp.inertia, boxInertia(size), tol));
  const Vector3 lo = centre - size / 2, hi = centre + size / 2;
  for (const auto& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(std::abs(v[k] - lo[k]) <= tol || std::abs(v[k] - hi[k]) <= tol) << v.transpose();
    }
  }
}

std::string base64(const std::string& bytes) {
  constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t chunk = 0;
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    for (std::size_t k = 0; k < 3; ++k)
      chunk = chunk << 8 | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(chunk >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

template <typename T>
void appendLittleEndian(std::string& out, T value) {
  static_assert(std::endian::native == std::endian::little, "the writers below assume a little-endian host");
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

std::uint32_t readU32(const std::string& bytes, std::size_t offset) {
  std::uint32_t v = 0;
  std::memcpy(&v, bytes.data() + offset, 4);
  return v;
}

// The MeshError message of loading `path`, or a recorded failure if it loads.
std::string meshErrorOf(const std::string& path) {
  try {
    loadMesh(path);
  } catch (const MeshError& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " loaded";
  return {};
}

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDirectory() / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }

  // The box as facets of an ASCII STL, each with its normal.
  static std::string asciiStl() {
    std::ostringstream s;
    s << "solid box\n";
    for (int f = 0; f < 6; ++f) {
      for (const auto& tri : {std::array{0, 1, 2}, std::array{0, 2, 3}}) {
        s << "  facet normal " << kQuadNormals[f][0] << ' ' << kQuadNormals[f][1] << ' ' << kQuadNormals[f][2]
          << "\n    outer loop\n";
        for (int k : tri) {
          const Vector3 c = fileBoxCorner(kQuads[f][k]);
          s << "      vertex " << c.x() << ' ' << c.y() << ' ' << c.z() << "\n";
        }
        s << "    endloop\n  endfacet\n";
      }
    }
    s << "endsolid box\n";
    return s.str();
  }

  // A binary STL: 80-byte header, triangle count, 50 bytes a facet. The header starts
  // with "solid" as some exporters write it; assimp goes by the file size first.
  static std::string binaryStl() {
    std::string out = "solid but binary: the size 84 + 50 n decides";
    out.resize(80, ' ');
    appendLittleEndian<std::uint32_t>(out, 12);
    for (int f = 0; f < 6; ++f) {
      for (const auto& tri : {std::array{0, 1, 2}, std::array{0, 2, 3}}) {
        for (int k = 0; k < 3; ++k) appendLittleEndian<float>(out, static_cast<float>(kQuadNormals[f][k]));
        for (int k : tri) {
          const Vector3 c = fileBoxCorner(kQuads[f][k]);
          for (int d = 0; d < 3; ++d) appendLittleEndian<float>(out, static_cast<float>(c[d]));
        }
        appendLittleEndian<std::uint16_t>(out, 0);
      }
    }
    return out;
  }

  // Collada in millimetres, the box about the origin moved by its node.
  static std::string collada(const std::string& upAxis) {
    return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>)" +
           upAxis + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="box" name="box"><mesh>
      <source id="box-positions">
        <float_array id="box-positions-array" count="24">
          -125 -250 -500   125 -250 -500   -125 250 -500   125 250 -500
          -125 -250  500   125 -250  500   -125 250  500   125 250  500
        </float_array>
        <technique_common><accessor source="#box-positions-array" count="8" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common>
      </source>
      <vertices id="box-vertices"><input semantic="POSITION" source="#box-positions"/></vertices>
      <polylist count="6">
        <input semantic="VERTEX" source="#box-vertices" offset="0"/>
        <vcount>4 4 4 4 4 4</vcount>
        <p>0 2 3 1  4 5 7 6  0 1 5 4  2 6 7 3  0 4 6 2  1 3 7 5</p>
      </polylist>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene"><node id="part" name="part">
      <translate>500 -250 125</translate>
      <instance_geometry url="#box"/>
    </node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
  }

  // glTF 2 with the buffer inline (data URI): the box about the origin, placed by its node.
  static std::string gltf(const std::string& nodeExtra) {
    std::string buffer;
    for (int i = 0; i < 8; ++i) {
      const Vector3 c = fileBoxCorner(i) - kFileBoxCentre;
      for (int d = 0; d < 3; ++d) appendLittleEndian<float>(buffer, static_cast<float>(c[d]));
    }
    for (const auto& q : kQuads)
      for (int k : {0, 1, 2, 0, 2, 3}) appendLittleEndian<std::uint16_t>(buffer, static_cast<std::uint16_t>(q[k]));
    return R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "translation": [0.5, -0.25, 0.125])" +
           nodeExtra + R"(}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
     "min": [-0.125, -0.25, -0.5], "max": [0.125, 0.25, 0.5]},
    {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}
  ],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 96, "target": 34962},
    {"buffer": 0, "byteOffset": 96, "byteLength": 72, "target": 34963}
  ],
  "buffers": [{"byteLength": 168, "uri": "data:application/octet-stream;base64,)" +
           base64(buffer) + R"("}]
}
)";
  }

  fs::path dir_;
};

TEST_F(MeshFiles, AsciiStlLoadsToTheBox) { expectFileBox(loadMesh(write("box.stl", asciiStl())), kTol); }

// An ASCII STL in capitals, as some CAD exporters write it, one with only its keywords in
// capitals, one after a blank line and one after a byte order mark (assimp alone refuses all
// four), and a binary one whose
// header starts with "SOLID": each the box.
TEST_F(MeshFiles, StlInCapitalsLoadsToTheBox) {
  std::string capitals = "  " + asciiStl();
  std::transform(capitals.begin(), capitals.end(), capitals.begin(), [](unsigned char c) { return std::toupper(c); });
  ASSERT_EQ(capitals.find("solid"), std::string::npos);
  expectFileBox(loadMesh(write("capitals.stl", capitals)), kTol);
  std::string keywords = asciiStl();
  for (const std::string word : {"facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet"})
    for (std::size_t at = keywords.find(word + " "); at != std::string::npos; at = keywords.find(word + " ", at + 1))
      std::transform(keywords.begin() + at, keywords.begin() + at + word.size(), keywords.begin() + at, [](unsigned char c) { return std::toupper(c); });
  ASSERT_NE(keywords.find("FACET NORMAL"), std::string::npos);
  expectFileBox(loadMesh(write("keywords.stl", keywords)), kTol);
  expectFileBox(loadMesh(write("blank_line.stl", "\n\r\n" + asciiStl())), kTol);
  expectFileBox(loadMesh(write("byte_order_mark.stl", "\xEF\xBB\xBF" + asciiStl())), kTol);
  std::string binary = binaryStl();
  binary.replace(0, 5, "SOLID");
  expectFileBox(loadMesh(write("capital_header.stl", binary)), kTol);
}

TEST_F(MeshFiles, BinaryStlLoadsToTheBox) {
  const std::string bytes = binaryStl();
  ASSERT_EQ(bytes.size(), 84u + 50u * 12);
  expectFileBox(loadMesh(write("box.stl", bytes)), kTol);
}

TEST_F(MeshFiles, ObjWithQuadsAndNormalsLoadsToTheBox) {
  // Quads (triangulated on load) and per-face normals (which must not keep corners apart).
  const std::string obj = R"(# box
o box
v 0.375 -0.5 -0.375
v 0.625 -0.5 -0.375
v 0.375 0 -0.375
v 0.625 0 -0.375
v 0.375 -0.5 0.625
v 0.625 -0.5 0.625
v 0.375 0 0.625
v 0.625 0 0.625
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
f 1//1 3//1 4//1 2//1
f 5//2 6//2 8//2 7//2
f 1//3 2//3 6//3 5//3
f 3//4 7//4 8//4 4//4
f 1//5 5//5 7//5 3//5
f 2//6 4//6 8//6 6//6
)";
  expectFileBox(loadMesh(write("box.obj", obj)), kTol);
}

TEST_F(MeshFiles, ObjInTwoObjectsIsWeldedAcrossMeshes) {
  // assimp makes one mesh per object; the four shared corners are joined again.
  const std::string obj = R"(v 0.375 -0.5 -0.375
v 0.625 -0.5 -0.375
v 0.375 0 -0.375
v 0.625 0 -0.375
v 0.375 -0.5 0.625
v 0.625 -0.5 0.625
v 0.375 0 0.625
v 0.625 0 0.625
o lid
f 5 6 8 7
o body
f 1 3 4 2
f 1 2 6 5
f 3 7 8 4
f 1 5 7 3
f 2 4 8 6
)";
  expectFileBox(loadMesh(write("two_objects.obj", obj)), kTol);
}

TEST_F(MeshFiles, UpperCaseExtensionIsReadAndOtherFormatsAreRefused) {
  expectFileBox(loadMesh(write("BOX.STL", asciiStl())), kTol);
  const std::string ply = write("box.ply", "ply\nformat ascii 1.0\nend_header\n");
  EXPECT_NE(meshErrorOf(ply).find("unsupported format '.ply'"), std::string::npos) << meshErrorOf(ply);
}

TEST_F(MeshFiles, ColladaAppliesUnitAndNodeAndKeepsZUpAsAuthored) {
  // Without the ignore-up-direction switch assimp would turn this Z_UP box into Y-up:
  // (x, y, z) -> (x, z, −y), centre (0.5, 0.125, 0.25).
  expectFileBox(loadMesh(write("z_up.dae", collada("Z_UP"))), kFloatTol);
}

TEST_F(MeshFiles, ColladaYUpIsKeptAsAuthoredToo) {
  expectFileBox(loadMesh(write("y_up.dae", collada("Y_UP"))), kFloatTol);
}

TEST_F(MeshFiles, GltfAppliesTheNodeTransform) { expectFileBox(loadMesh(write("box.gltf", gltf(""))), kTol); }

TEST_F(MeshFiles, MirroringNodeKeepsTheTrianglesOutward) {
  // x -> −x flips every triangle's winding; loadMesh re-winds them.
  expectFileBox(loadMesh(write("mirrored.gltf", gltf(R"(, "scale": [-1, 1, 1])"))), kTol);
}

TEST_F(MeshFiles, ScaleIsAppliedInTheMeshFrame) {
  const std::string path = write("box.stl", asciiStl());
  const Vector3 scale(2, 3, 0.5);
  expectFileBox(loadMesh(path, scale), kTol, kFileBoxSize.cwiseProduct(scale), kFileBoxCentre.cwiseProduct(scale));
  // A mirroring scale stays outward.
  expectFileBox(loadMesh(path, Vector3(-1, 1, 1)), kTol, kFileBoxSize, Vector3(-0.5, -0.25, 0.125));
  EXPECT_THROW(loadMesh(path, Vector3(1, 0, 1)), MeshError);
}

TEST_F(MeshFiles, MissingGarbageAndEmptyFilesNameThePath) {
  const std::string missing = (dir_ / "missing.stl").string();
  EXPECT_NE(meshErrorOf(missing).find(missing), std::string::npos);
  EXPECT_NE(meshErrorOf(missing).find("no such file"), std::string::npos);

  const std::string garbage = write("garbage.stl", std::string("this is not a mesh\n\x01\x02\x03\xff", 23));
  const std::string stlError = meshErrorOf(garbage);
  EXPECT_NE(stlError.find(garbage), std::string::npos) << stlError;

  const std::string truncated = write("truncated.dae", collada("Z_UP").substr(0, 400));
  const std::string daeError = meshErrorOf(truncated);
  EXPECT_NE(daeError.find(truncated), std::string::npos) << daeError;

  const std::string corrupt = write("corrupt.glb", "glTF\x02\x00\x00\x00 nonsense");
  EXPECT_NE(meshErrorOf(corrupt).find(corrupt), std::string::npos);

  // Points and a line, no face.
  const std::string noFaces = write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n");
  const std::string noFacesError = meshErrorOf(noFaces);
  EXPECT_NE(noFacesError.find(noFaces), std::string::npos) << noFacesError;

  EXPECT_NE(meshErrorOf(dir_.string()).find("not a regular file"), std::string::npos);
}

// ---------------------------------------------------------------------------------------
// URIs

std::string meshUriErrorOf(const std::string& uri, const std::string& urdfDirectory,
                           const std::vector<std::string>& searchPath) {
  try {
    const std::string found = resolveMeshUri(uri, urdfDirectory, searchPath);
    ADD_FAILURE() << uri << " resolved to " << found;
  } catch (const MeshError& e) {
    return e.what();
  }
  return {};
}

TEST_F(MeshFiles, ResolvesPackageFileAndRelativeUris) {
  // ws/src/my_robot/{urdf/robot.urdf, meshes/base.stl}, an overlay with its own my_robot,
  // a mesh beside the URDF and an absolute one with a space in its name.
  const std::string src = (dir_ / "ws" / "src").string();
  const std::string urdfDir = src + "/my_robot/urdf";
  const std::string inPackage = write("ws/src/my_robot/meshes/base.stl", "x");
  const std::string inOverlay = write("overlay/my_robot/meshes/base.stl", "x");
  const std::string besideUrdf = write("ws/src/my_robot/urdf/local.stl", "x");
  const std::string fallback = write("ws/src/my_robot/urdf/meshes/fallback.stl", "x");
  const std::string absolute = write("abs/my part.stl", "x");
  const std::string overlay = (dir_ / "overlay").string();
  const std::string nowhere = (dir_ / "nowhere").string();

  // package:// — the search path first, then folders above the URDF holding the package.
  EXPECT_EQ(resolveMeshUri("package://my_robot/meshes/base.stl", urdfDir, {}), inPackage);
  EXPECT_EQ(resolveMeshUri("package://my_robot/meshes/base.stl", urdfDir + "/", {}), inPackage);
  EXPECT_EQ(resolveMeshUri("package://my_robot/meshes/base.stl", urdfDir, {nowhere, overlay}), inOverlay);
  // ... and finally the rest of the URI beside the URDF.
  EXPECT_EQ(resolveMeshUri("package://other_robot/meshes/fallback.stl", urdfDir, {overlay}), fallback);
  // $(find my_robot)/… and file://$(find my_robot)/…, as versions of moveit_resources' panda.urdf
  // name their meshes, are package://my_robot/…, over HTTP too
  for (const std::string prefix : {"", "file://"}) {
    EXPECT_EQ(resolveMeshUri(prefix + "$(find my_robot)/meshes/base.stl", urdfDir, {}), inPackage);
    EXPECT_EQ(resolveMeshUri(prefix + "$(find my_robot)/meshes/base.stl", urdfDir, {nowhere, overlay}), inOverlay);
    EXPECT_EQ(resolveMeshUri(prefix + "$(find my_robot)/meshes/base.stl", "", {overlay}, MeshAccess::kInsideSearchPath),
              fs::weakly_canonical(inOverlay).string());
  }

  // file://, percent-escapes decoded.
  std::string escaped = "file://" + absolute;
  escaped.replace(escaped.find(' '), 1, "%20");
  EXPECT_EQ(resolveMeshUri(escaped, urdfDir, {}), absolute);
  EXPECT_EQ(resolveMeshUri("file://localhost" + absolute, urdfDir, {}), absolute);

  // Paths: relative to the URDF's folder, normalised; absolute as is.
  EXPECT_EQ(resolveMeshUri("local.stl", urdfDir, {}), besideUrdf);
  EXPECT_EQ(resolveMeshUri("../meshes/base.stl", urdfDir, {}), inPackage);
  EXPECT_EQ(resolveMeshUri(absolute, "", {}), absolute);
}

TEST_F(MeshFiles, UnresolvableUrisListThePlacesTried) {
  const std::string urdfDir = (dir_ / "ws/src/my_robot/urdf").string();
  write("ws/src/my_robot/meshes/base.stl", "x");
  const std::string overlay = (dir_ / "overlay").string();

  const std::string message = meshUriErrorOf("package://my_robot/meshes/missing.stl", urdfDir, {overlay});
  EXPECT_NE(message.find("package://my_robot/meshes/missing.stl"), std::string::npos) << message;
  for (const std::string& place : {overlay + "/my_robot/meshes/missing.stl",
                                   (dir_ / "ws/src/my_robot/meshes/missing.stl").string(),
                                   urdfDir + "/meshes/missing.stl"}) {
    EXPECT_NE(message.find(place), std::string::npos) << place << " not in: " << message;
  }

  const std::string noPackage = meshUriErrorOf("package://ghost/a.stl", urdfDir, {});
  EXPECT_NE(noPackage.find("holds package ghost"), std::string::npos) << noPackage;

  EXPECT_NE(meshUriErrorOf("http://example.com/a.stl", urdfDir, {}).find("unsupported scheme"), std::string::npos);
  EXPECT_NE(meshUriErrorOf("package://my_robot", urdfDir, {}).find("package://<package>/<path>"),
            std::string::npos);
  EXPECT_NE(meshUriErrorOf("", urdfDir, {}).find("empty"), std::string::npos);
  // URDF text without a folder: a relative path has nowhere to be.
  EXPECT_NE(meshUriErrorOf("local.stl", "", {}).find("no URDF directory"), std::string::npos);
}

// What a request to a server may name: package:// inside the search path, nothing else.
std::string accessErrorOf(const std::string& uri, const std::vector<std::string>& searchPath) {
  try {
    const std::string found = resolveMeshUri(uri, "", searchPath, MeshAccess::kInsideSearchPath);
    ADD_FAILURE() << uri << " resolved to " << found;
  } catch (const MeshAccessError& e) {
    return e.what();
  } catch (const MeshError& e) {
    ADD_FAILURE() << uri << ": not an access error: " << e.what();
  }
  return {};
}

TEST_F(MeshFiles, ConfinedUrisOpenOnlyFilesInsideTheSearchPath) {
  // served/robot/meshes/part.stl, a file outside the served folder, a link in the package to
  // it, and the served folder reached through a link of its own.
  const std::string served = (dir_ / "served").string();
  const std::string part = write("served/robot/meshes/part.stl", "x");
  const std::string secret = write("secret/part.stl", "x");
  fs::create_symlink(secret, dir_ / "served/robot/meshes/escape.stl");
  fs::create_symlink(dir_ / "secret", dir_ / "served/robot/elsewhere");
  fs::create_symlink(dir_ / "served", dir_ / "served_link");
  const std::vector<std::string> searchPath = {served};

  EXPECT_EQ(resolveMeshUri("package://robot/meshes/part.stl", "", searchPath, MeshAccess::kInsideSearchPath), part);
  EXPECT_EQ(resolveMeshUri("package://robot/meshes/./part.stl", "", {(dir_ / "served_link").string()},
                           MeshAccess::kInsideSearchPath),
            part);

  // Schemes and paths that name files directly, each of them an existing file.
  std::string escaped = "file://" + secret;
  escaped.replace(escaped.rfind('/'), 1, "%2F");
  for (const std::string& uri : {"file://" + secret, "file://localhost" + secret, escaped, secret,
                                 std::string("../secret/part.stl"), std::string("secret/part.stl")})
    EXPECT_NE(accessErrorOf(uri, searchPath).find("only package://"), std::string::npos) << uri;
  // `..` out of the package, and links that lead out of the served folder.
  for (const std::string& uri : {std::string("package://robot/../../secret/part.stl"), std::string("package://robot/meshes/../../../secret/part.stl"),
                                 std::string("package://../secret/part.stl"), "package://robot/" + secret})
    EXPECT_NE(accessErrorOf(uri, searchPath).find("leaves its package"), std::string::npos) << uri;
  for (const char* uri : {"package://robot/meshes/escape.stl", "package://robot/elsewhere/part.stl"})
    EXPECT_NE(accessErrorOf(uri, searchPath).find("symbolic link"), std::string::npos) << uri;

  // A missing file is an ordinary mesh error that names no folder of the server.
  try {
    resolveMeshUri("package://robot/meshes/missing.stl", "", searchPath, MeshAccess::kInsideSearchPath);
    ADD_FAILURE() << "a missing mesh resolved";
  } catch (const MeshAccessError& e) {
    ADD_FAILURE() << e.what();
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).find(dir_.string()), std::string::npos) << e.what();
  }
  // The command line still reads what it is given.
  EXPECT_EQ(resolveMeshUri("file://" + secret, "", searchPath), secret);
}

// ---------------------------------------------------------------------------------------
// GLB export

// Triangle i of `b` has the positions of triangle i of `a` (float32 round trip), in the
// same cyclic order.
void expectSameTriangles(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t i = 0; i < a.triangles.size(); ++i) {
    bool same = false;
    for (int shift = 0; shift < 3 && !same; ++shift) {
      same = true;
      for (int k = 0; k < 3; ++k) {
        const Vector3& p = a.vertices[a.triangles[i][k]];
        const Vector3& q = b.vertices[b.triangles[i][(k + shift) % 3]];
        same = same && (p - q).lpNorm<Eigen::Infinity>() <= 1e-7 * std::max(1.0, p.lpNorm<Eigen::Infinity>());
      }
    }
    EXPECT_TRUE(same) << "triangle " << i;
  }
}

TEST_F(MeshFiles, GlbRoundTripGivesBackTheTriangles) {
  struct Case {
    const char* name;
    TriangleMesh mesh;
    std::uint32_t binBytes;  // 24 bytes a vertex (position + normal) + 12 a triangle
  };
  const std::vector<Case> cases = {
      // A box keeps sharp edges: 4 vertices a face, 24 · 24 + 12 · 12 = 720.
      {"box", transformed(boxMesh(Vector3(0.3, 0.5, 0.7)), Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.2, 0.3))),
       720},
      // A 48-gon cylinder: ring vertices once for the smooth side, once for their cap,
      // plus the cap centres: (4 · 48 + 2) · 24 + 192 · 12 = 6960.
      {"cylinder", cylinderMesh(0.05, 0.3, 48), 6960},
      // A UV sphere is smooth everywhere: (2 + 23 · 48) · 24 + 2208 · 12 = 53040.
      {"sphere", sphereMesh(0.1, 24, 48), 53040},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string glb = exportGlb(c.mesh);
    ASSERT_GE(glb.size(), 28u);
    EXPECT_EQ(glb.substr(0, 4), "glTF");
    EXPECT_EQ(readU32(glb, 4), 2u);           // version
    EXPECT_EQ(readU32(glb, 8), glb.size());   // total length
    const std::uint32_t jsonLength = readU32(glb, 12);
    EXPECT_EQ(readU32(glb, 16), 0x4E4F534Au);  // "JSON"
    const std::string json = glb.substr(20, jsonLength);
    EXPECT_NE(json.find("\"NORMAL\""), std::string::npos);
    ASSERT_GE(glb.size(), 28u + jsonLength);
    EXPECT_EQ(readU32(glb, 20 + jsonLength), c.binBytes);
    EXPECT_EQ(readU32(glb, 24 + jsonLength), 0x004E4942u);  // "BIN\0"

    const TriangleMesh back = loadMesh(write(std::string(c.name) + ".glb", glb));
    EXPECT_EQ(back.vertices.size(), c.mesh.vertices.size());
    expectSameTriangles(c.mesh, back);
    const MeshMassProperties before = meshMassProperties(c.mesh), after = meshMassProperties(back);
    EXPECT_TRUE(after.closed);
    EXPECT_TRUE(after.outward);
    EXPECT_TRUE(relativelyNear(after.volume, before.volume, kFloatTol));
    EXPECT_TRUE(relativelyNear(after.centroid, before.centroid, kFloatTol, 0.1));
    EXPECT_TRUE(relativelyNear(after.inertia, before.inertia, kFloatTol));
  }
  EXPECT_THROW(exportGlb(TriangleMesh{}), MeshError);
}

}  // namespace
}  // namespace appell::model

namespace appell::model {
namespace {

// package:// through a package path: the package sits two folders down in a workspace that is
// not above the URDF, as `--package-path ws/src` finds it in a colcon or catkin workspace.
TEST(PackagePath, FindsPackagesNestedInAWorkspace) {
  const test::RosPackageTree tree = test::writeRosPackageTree("package_path");
  const std::vector<std::string> searchPath = packageSearchPath({tree.workspace, "/no/such/folder"});
  EXPECT_EQ(searchPath, (std::vector<std::string>{tree.workspace, tree.workspace + "/vendor_robots"}));
  std::ifstream in(tree.urdfPath);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string urdfDirectory = fs::path(tree.urdfPath).parent_path().string();

  const VisualSet found = loadVisuals(text, urdfDirectory, searchPath);
  EXPECT_TRUE(found.errors.empty()) << found.errors.front();
  ASSERT_EQ(found.visuals.size(), 2u);
  const Visual& arm = found.visuals[0].link == "arm" ? found.visuals[0] : found.visuals[1];
  EXPECT_EQ(arm.source, tree.workspace + "/vendor_robots/demo_description/meshes/arm.dae");
  EXPECT_EQ(arm.mesh.triangles.size(), 4u);
  // The DAE's tetrahedron, scaled 4 × along x: its corner at 0.1 m along x is at 0.4 m.
  double reach = 0;
  for (const Eigen::Vector3d& p : arm.mesh.vertices) reach = std::max(reach, p.x());
  EXPECT_NEAR(reach, 0.4, 1e-7);  // assimp reads single precision

  // A package folder named on its own, as ROS_PACKAGE_PATH often does, resolves too.
  const std::string package = tree.workspace + "/vendor_robots/demo_description";
  EXPECT_TRUE(loadVisuals(text, urdfDirectory, packageSearchPath({package})).errors.empty());

  const VisualSet lost = loadVisuals(text, urdfDirectory, {});
  ASSERT_EQ(lost.errors.size(), 2u);
  for (const std::string& error : lost.errors)
    EXPECT_NE(error.find("no folder above " + urdfDirectory + " holds package demo_description"), std::string::npos) << error;
  fs::remove_all(tree.root);
}

// ROS finds a package by the <name> of its package.xml, not by its folder: a clone or a
// download unpacked as demo_description-main is the package demo_description. Repositories
// linked into the workspace are followed, and folders marked COLCON_IGNORE (CATKIN_IGNORE,
// AMENT_IGNORE) are not searched, as colcon and catkin do.
TEST(PackagePath, FindsPackagesByTheirNameThroughLinksAndNotInIgnoredFolders) {
  const test::RosPackageTree tree = test::writeRosPackageTree("package_name");
  std::ifstream in(tree.urdfPath);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string urdfDirectory = fs::path(tree.urdfPath).parent_path().string();
  const fs::path workspace = tree.workspace, package = workspace / "vendor_robots" / "demo_description";
  // Renamed: found by its package.xml.
  const fs::path renamed = workspace / "vendor_robots" / "demo_description-main";
  fs::rename(package, renamed);
  const VisualSet byName = loadVisuals(text, urdfDirectory, packageSearchPath({tree.workspace}));
  EXPECT_TRUE(byName.errors.empty()) << byName.errors.front();
  // Beside the URDF, as a download unpacks it: found by the walk up from the URDF too.
  const fs::path urdfInPackage = renamed / "demo.urdf";
  fs::copy_file(tree.urdfPath, urdfInPackage);
  EXPECT_TRUE(loadVisuals(text, renamed.string(), {}).errors.empty());
  // Linked into the workspace from elsewhere: followed.
  const fs::path outside = fs::path(tree.root) / "git";
  fs::create_directories(outside);
  fs::rename(workspace / "vendor_robots", outside / "vendor_robots");
  fs::create_directory_symlink(outside / "vendor_robots", workspace / "vendor_robots");
  EXPECT_TRUE(loadVisuals(text, urdfDirectory, packageSearchPath({tree.workspace})).errors.empty());
  // Marked to be ignored: not searched.
  std::ofstream(outside / "vendor_robots" / "COLCON_IGNORE") << "";
  EXPECT_EQ(loadVisuals(text, urdfDirectory, packageSearchPath({tree.workspace})).errors.size(), 2u);
  fs::remove_all(tree.root);
}

// What a server's requests may open (the search path's folders inside the folders its command
// line names, with MeshAccess::kInsideSearchPath). A folder linked in from elsewhere lends none
// of its files, package or not, and says nothing of what is there; a package named on its own
// serves itself, not the packages beside it.
TEST(PackagePath, AServerOpensNothingThroughALinkOutOfItsFolders) {
  const test::RosPackageTree tree = test::writeRosPackageTree("served");
  std::ifstream in(tree.urdfPath);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path workspace = tree.workspace, elsewhere = fs::path(tree.root) / "git";
  const auto served = [](const std::vector<std::string>& roots) { return foldersInside(packageSearchPath(roots), roots); };
  const auto servedErrors = [&](const std::string& urdf, const std::vector<std::string>& roots) {
    try {
      return loadVisuals(urdf, "", served(roots), MeshAccess::kInsideSearchPath).errors.size();
    } catch (const MeshAccessError&) {
      return std::size_t{100};  // refused
    }
  };
  EXPECT_EQ(servedErrors(text, {tree.workspace}), 0u);
  // the package named on its own serves itself; a package beside it is not served
  const fs::path package = workspace / "vendor_robots" / "demo_description";
  fs::create_directories(workspace / "vendor_robots" / "sibling" / "meshes");
  std::ofstream(workspace / "vendor_robots" / "sibling" / "package.xml") << "<package><name>sibling</name></package>";
  fs::copy_file(package / "meshes" / "base.stl", workspace / "vendor_robots" / "sibling" / "meshes" / "base.stl");
  std::string sibling = text;
  for (std::size_t at; (at = sibling.find("package://demo_description/")) != std::string::npos;)
    sibling.replace(at, std::string("package://demo_description/").size(), "package://sibling/");
  EXPECT_EQ(servedErrors(text, {package.string()}), 0u);
  EXPECT_EQ(served({package.string()}), std::vector<std::string>{package.string()});
  EXPECT_EQ(servedErrors(sibling, {tree.workspace}), 1u);  // its base.stl read; it has no arm.dae
  EXPECT_EQ(servedErrors(sibling, {package.string()}), 2u);
  // the packages' folder moved out and linked back in: the CLI follows the link, a server opens nothing through it
  fs::create_directories(elsewhere);
  fs::rename(workspace / "vendor_robots", elsewhere / "vendor_robots");
  fs::create_directory_symlink(elsewhere, workspace / "linked");
  EXPECT_TRUE(loadVisuals(text, "", packageSearchPath({tree.workspace})).errors.empty());
  EXPECT_EQ(served({tree.workspace}), std::vector<std::string>{tree.workspace});
  EXPECT_EQ(servedErrors(text, {tree.workspace}), 2u);  // both meshes: no such file in the served packages
  // through the link by its name: refused alike for a file there and one that is not
  for (const char* file : {"vendor_robots/demo_description/meshes/base.stl", "vendor_robots/demo_description/meshes/none.stl"}) {
    std::string linked = text;
    linked.replace(linked.find("package://demo_description/meshes/base.stl"), std::string("package://demo_description/meshes/base.stl").size(),
                   std::string("package://linked/") + file);
    EXPECT_EQ(servedErrors(linked, {tree.workspace}), 100u) << file;
  }
  fs::remove_all(tree.root);
}

// A mesh that is not there: its link, if it has mass, drawn as its inertia's box (sides
// √(6 (I_b + I_c − I_a) / m)) at its <inertial> origin in the mesh's colour; links drawn keep
// their geometry; with every mesh read, nothing is added; with no visual, every link with mass.
TEST(InertiaBoxes, StandInForMissingMeshes) {
  const std::string text = R"(<robot name="r"><link name="base"/>
  <link name="arm"><visual><geometry><mesh filename="package://nowhere/arm.stl"/></geometry>
    <material name="orange"><color rgba="1 0.5 0 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0.2" rpy="0 0 0.5"/><mass value="2"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="light"/>
  <link name="plate"><visual><geometry><box size="0.1 0.1 0.01"/></geometry></visual>
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="k" type="fixed"><parent link="arm"/><child link="light"/></joint>
  <joint name="p" type="fixed"><parent link="arm"/><child link="plate"/></joint></robot>)";
  VisualSet visuals = loadVisuals(text, "", {});
  ASSERT_EQ(visuals.errors.size(), 1u);
  ASSERT_EQ(visuals.visuals.size(), 1u);  // the plate's box
  addInertiaBoxesWhereMeshesAreMissing(visuals, text);
  ASSERT_EQ(visuals.visuals.size(), 2u);  // the arm's stand-in; none for the plate (drawn) or the massless link
  const Visual& box = visuals.visuals[1];
  EXPECT_EQ(box.name, "arm_inertia");
  EXPECT_TRUE(box.rgba.isApprox(Eigen::Vector4d(1, 0.5, 0, 1)));  // the colour its mesh was to have
  EXPECT_TRUE(box.origin.translation().isApprox(Eigen::Vector3d(0.1, 0, 0.2)));
  EXPECT_NEAR(std::atan2(box.origin.linear()(1, 0), box.origin.linear()(0, 0)), 0.5, 1e-12);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3d& p : box.mesh.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  EXPECT_TRUE((hi - lo).isApprox(Eigen::Vector3d(std::sqrt(0.15), std::sqrt(0.15), std::sqrt(0.45)), 1e-12)) << (hi - lo).transpose();
  VisualSet whole;
  whole.visuals.push_back(box);
  addInertiaBoxesWhereMeshesAreMissing(whole, text);
  EXPECT_EQ(whole.visuals.size(), 1u);
  VisualSet bare;  // no visual at all: every link with mass
  addInertiaBoxesWhereMeshesAreMissing(bare, text);
  EXPECT_EQ(bare.visuals.size(), 2u);
  // A massless link whose mesh is missing (ROS-Industrial's descriptions have no <inertial>):
  // a 3 cm cube at its origin, in its colour; the robot was drawn as nothing.
  std::string massless = text;
  massless.erase(massless.find("<inertial><origin"), massless.find("</inertial></link>") + 11 - massless.find("<inertial><origin"));
  VisualSet lost = loadVisuals(massless, "", {});
  addInertiaBoxesWhereMeshesAreMissing(lost, massless);
  ASSERT_EQ(lost.visuals.size(), 2u);
  const Visual& cube = lost.visuals[1];
  EXPECT_EQ(cube.name, "arm_inertia");
  EXPECT_TRUE(cube.rgba.isApprox(Eigen::Vector4d(1, 0.5, 0, 1)));
  EXPECT_TRUE(cube.origin.isApprox(Eigen::Isometry3d::Identity()));
  lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3d& p : cube.mesh.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  EXPECT_TRUE((hi - lo).isApprox(Eigen::Vector3d::Constant(0.03), 1e-12)) << (hi - lo).transpose();
}

// A mesh named by many visuals is read once, and a budget stops the reading once it is passed
// (a request naming a large served mesh 12 times took 25 s and 1 GB before it was refused).
TEST(InertiaBoxes, AMeshNamedManyTimesAndATriangleBudget) {
  std::string text = R"(<robot name="r"><link name="base"/><link name="arm">)";
  for (int k = 0; k < 12; ++k)
    text += R"(<visual><geometry><mesh filename="package://fanuc_lrmate200ic5h/meshes/link_1.stl"/></geometry></visual>)";
  text += R"(</link><joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  const std::vector<std::string> models = {APPELL_SOURCE_DIR "/models"};
  const VisualSet all = loadVisuals(text, "", models);
  ASSERT_EQ(all.visuals.size(), 12u);
  const std::size_t each = all.visuals[0].mesh.triangles.size();
  ASSERT_GT(each, 100u);
  for (const Visual& v : all.visuals) EXPECT_EQ(v.mesh.triangles.size(), each);
  EXPECT_TRUE(all.visuals[11].mesh.vertices == all.visuals[0].mesh.vertices);
  const VisualSet partial = loadVisuals(text, "", models, MeshAccess::kAnyFile, 2 * each + 1);
  EXPECT_EQ(partial.visuals.size(), 3u);  // the third passes the budget; no fourth is read
}

// A material of a texture alone is not a colour (urdfdom leaves it a default black): such a
// visual is drawn grey, as one without material.
TEST(InertiaBoxes, ATextureAloneIsNoColour) {
  const std::string text = R"(<robot name="r"><link name="base"/><link name="arm">
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="tex"><texture filename="package://x/t.png"/></material></visual>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="black"><color rgba="0 0 0 1"/></material></visual></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  const VisualSet v = loadVisuals(text, "", {});
  ASSERT_EQ(v.visuals.size(), 2u);
  EXPECT_TRUE(v.visuals[0].rgba.isApprox(Eigen::Vector4d(0.7, 0.7, 0.7, 1.0))) << v.visuals[0].rgba.transpose();
  EXPECT_TRUE(v.visuals[1].rgba.isApprox(Eigen::Vector4d(0, 0, 0, 1)));  // black asked for is black
}

TEST(PackagePath, RosPackagePathIsColonSeparated) {
  ::setenv("ROS_PACKAGE_PATH", "/opt/ros/humble/share::/home/user/ws/src", 1);
  EXPECT_EQ(rosPackagePath(), (std::vector<std::string>{"/opt/ros/humble/share", "/home/user/ws/src"}));
  ::unsetenv("ROS_PACKAGE_PATH");
  EXPECT_TRUE(rosPackagePath().empty());
}

}  // namespace
}  // namespace appell::model

namespace appell::model {
namespace {

// An OBJ of two quads in two .mtl materials comes back as two coloured parts; the quads
// without materials, and an STL, as one part without a colour.
TEST(MeshParts, OneColouredPartPerMaterial) {
  const fs::path dir = test::scratchDirectory() / "parts";
  fs::create_directories(dir);
  std::ofstream(dir / "two.mtl") << "newmtl red\nKd 0.8 0.1 0.1\nd 1\nnewmtl glass\nKd 0.2 0.4 0.9\nd 0.5\n";
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
  std::ofstream(dir / "two.obj") << "mtllib two.mtl\n" << vertices << "usemtl red\nf 1 2 3 4\nusemtl glass\nf 5 6 7 8\n";
  const std::vector<MeshPart> parts = loadMeshParts((dir / "two.obj").string());
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].mesh.triangles.size(), 2u);
  EXPECT_EQ(parts[1].mesh.triangles.size(), 2u);
  ASSERT_TRUE(parts[0].rgba && parts[1].rgba);
  EXPECT_TRUE(parts[0].rgba->isApprox(Eigen::Vector4d(0.8, 0.1, 0.1, 1), 1e-6)) << parts[0].rgba->transpose();
  EXPECT_TRUE(parts[1].rgba->isApprox(Eigen::Vector4d(0.2, 0.4, 0.9, 0.5), 1e-6)) << parts[1].rgba->transpose();
  EXPECT_NEAR(parts[1].mesh.vertices[0].z(), 1.0, 1e-12);

  std::ofstream(dir / "plain.obj") << vertices << "f 1 2 3 4\nf 5 6 7 8\n";
  const std::vector<MeshPart> plain = loadMeshParts((dir / "plain.obj").string());
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_FALSE(plain[0].rgba.has_value());
  EXPECT_EQ(plain[0].mesh.triangles.size(), 4u);
  const std::vector<MeshPart> stl =
      loadMeshParts(std::string(APPELL_SOURCE_DIR) + "/models/fanuc_lrmate200ic5h/meshes/base_link.stl");
  ASSERT_EQ(stl.size(), 1u);
  EXPECT_FALSE(stl[0].rgba.has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace appell::model
