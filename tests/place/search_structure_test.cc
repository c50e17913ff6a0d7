// Approximate route search: HNSW and IVF structures find revisited places, persist
// with the route image (same answers after a reload), and a flat route can be rebuilt
// as approximate without changing what it holds. Version-1 images still load.
#include "lib/place/search_structure.h"

#include <cstring>
#include <random>

#include "gtest/gtest.h"
#include "lib/place/byte_image.h"
#include "lib/place/route_index.h"
#include "tests/place/place_fixtures.h"

namespace radarplace::place {
namespace {

constexpr int kDim = 32;

std::vector<Place> Places(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<Place> places;
  for (int i = 0; i < n; ++i) places.push_back(MakePlace(kDim, &rng, 1000 + i));
  return places;
}

// Fraction of noisy revisits of every 10th place whose best candidate is that place.
double RevisitRecall(const RouteIndex& index, const std::vector<Place>& places) {
  std::mt19937 rng(99);
  int hits = 0, total = 0;
  for (size_t i = 0; i < places.size(); i += 10) {
    const Place q = Revisit(places[i], 0.02f, &rng);
    auto r = index.Search(q.mean.data(), q.variance.data(), {1, 25, Rerank::kKl});
    EXPECT_TRUE(r.ok()) << r.status();
    hits += r.ok() && !r->empty() && (*r)[0].place_id == static_cast<int64_t>(i);
    ++total;
  }
  return double(hits) / total;
}

RouteIndex IndexWith(SearchKind kind, const std::vector<Place>& places) {
  RouteIndexOptions o;
  o.search.kind = kind;
  RouteIndex index(kDim, o);
  EXPECT_TRUE(index.AddBatch(places).ok());
  return index;
}

TEST(SearchStructure, ParsesKindNames) {
  EXPECT_EQ(*ParseSearchKind("hnsw"), SearchKind::kHnsw);
  EXPECT_EQ(*ParseSearchKind("ivf"), SearchKind::kIvf);
  EXPECT_EQ(*ParseSearchKind("flat"), SearchKind::kFlat);
  auto bad = ParseSearchKind("annoy");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("annoy"), std::string::npos);
}

TEST(SearchStructure, ApproximateIndicesRecoverKnownPlaces) {
  const auto places = Places(4000, 3);
  for (SearchKind kind : {SearchKind::kFlat, SearchKind::kHnsw, SearchKind::kIvf}) {
    RouteIndex index = IndexWith(kind, places);
    EXPECT_EQ(index.search_options().kind, kind);
    EXPECT_GE(RevisitRecall(index, places), 0.95) << SearchKindName(kind);
  }
}

TEST(SearchStructure, ApproximateCandidatesCarryExactDistances) {
  const auto places = Places(2000, 4);
  RouteIndex flat = IndexWith(SearchKind::kFlat, places);
  RouteIndex hnsw = IndexWith(SearchKind::kHnsw, places);
  std::mt19937 rng(5);
  const Place q = Revisit(places[123], 0.02f, &rng);
  auto a = flat.Search(q.mean.data(), q.variance.data(), {1, 10});
  auto b = hnsw.Search(q.mean.data(), q.variance.data(), {1, 10});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ((*a)[0].place_id, (*b)[0].place_id);
  EXPECT_FLOAT_EQ((*a)[0].kl, (*b)[0].kl);
  EXPECT_FLOAT_EQ((*a)[0].cosine_distance, (*b)[0].cosine_distance);
}

TEST(SearchStructure, PersistsWithTheRouteImageAndAnswersIdentically) {
  const auto places = Places(3000, 6);
  for (SearchKind kind : {SearchKind::kHnsw, SearchKind::kIvf}) {
    RouteIndex index = IndexWith(kind, places);
    auto back = RouteIndex::Deserialize(index.Serialize());
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->search_options().kind, kind);
    EXPECT_EQ(back->search_options().ivf_nlist, index.search_options().ivf_nlist);
    std::mt19937 rng(8);
    for (int i = 0; i < 3000; i += 97) {
      const Place q = Revisit(places[i], 0.05f, &rng);
      auto a = index.Search(q.mean.data(), q.variance.data(), {10, 25});
      auto b = back->Search(q.mean.data(), q.variance.data(), {10, 25});
      ASSERT_TRUE(a.ok() && b.ok());
      ASSERT_EQ(a->size(), b->size());
      for (size_t j = 0; j < a->size(); ++j) {
        EXPECT_EQ((*a)[j].place_id, (*b)[j].place_id) << SearchKindName(kind) << " query " << i;
        EXPECT_EQ((*a)[j].kl, (*b)[j].kl);
      }
    }
    // Appending after a reload keeps using the same structure.
    auto more = Places(50, 60);
    ASSERT_TRUE(back->AddBatch(more).ok());
    EXPECT_EQ(back->size(), 3050u);
    auto found = back->Search(more[7].mean.data(), more[7].variance.data(), {1, 25});
    ASSERT_TRUE(found.ok());
    EXPECT_EQ((*found)[0].place_id, 3007);
  }
}

TEST(SearchStructure, RebuildChangesStructureNotPlaces) {
  const auto places = Places(1500, 9);
  RouteIndex index = IndexWith(SearchKind::kFlat, places);
  SearchStructureOptions hnsw;
  hnsw.kind = SearchKind::kHnsw;
  index.Rebuild(hnsw);
  EXPECT_EQ(index.search_options().kind, SearchKind::kHnsw);
  EXPECT_EQ(index.size(), 1500u);
  EXPECT_GE(RevisitRecall(index, places), 0.95);
  auto p = index.GetPlace(42);
  ASSERT_TRUE(p.ok());
  for (int k = 0; k < kDim; ++k) EXPECT_NEAR(p->mean[k], places[42].mean[k], 1e-6);
}

TEST(SearchStructure, ReadsVersionOneImages) {
  // The first image format: exact families, flat search, no structure section.
  const auto places = Places(20, 10);
  ByteWriter w;
  PutOldImageStart(&w, 1, kDim, places.size());
  for (const Place& p : places) {
    PutOldPlaceInfo(&w, p);
    w.Floats(p.mean);
    w.Floats(p.variance);
  }
  auto index = RouteIndex::Deserialize(w.Finish());
  ASSERT_TRUE(index.ok()) << index.status();
  EXPECT_EQ(index->size(), 20u);
  EXPECT_EQ(index->search_options().kind, SearchKind::kFlat);
  auto r = index->Search(places[11].mean.data(), places[11].variance.data(), {1, 5});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0].place_id, 11);
  EXPECT_EQ((*r)[0].run, places[11].run);
}

TEST(SearchStructure, CorruptStructureBytesAreDataLoss) {
  RouteIndex index = IndexWith(SearchKind::kHnsw, Places(200, 11));
  std::string bytes = index.Serialize();
  bytes[bytes.size() - 40] ^= 0x5a;  // inside the HNSW section
  auto back = RouteIndex::Deserialize(bytes);
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().code(), absl::StatusCode::kDataLoss);
}

// An image whose checksum is right but whose graph is not one the writer could make
// (a link to a node that does not exist) is refused before any search could follow it.
TEST(SearchStructure, ImpossibleGraphIsDataLossEvenWithAValidChecksum) {
  RouteIndex index = IndexWith(SearchKind::kHnsw, Places(200, 12));
  std::string body = index.Serialize();
  body.resize(body.size() - 8);  // drop the checksum
  const int32_t missing = 1 << 30;
  std::memcpy(&body[body.size() - 4], &missing, 4);  // the last link of the last node
  ByteWriter w;
  w.Bytes(body.data(), body.size());
  auto back = RouteIndex::Deserialize(w.Finish());
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(back.status().message().find("link"), std::string::npos) << back.status();

  RouteIndex ivf = IndexWith(SearchKind::kIvf, Places(400, 13));
  body = ivf.Serialize();
  body.resize(body.size() - 8);
  const int32_t no_cell = 99999;
  std::memcpy(&body[body.size() - 4], &no_cell, 4);  // the last place's cell
  ByteWriter v;
  v.Bytes(body.data(), body.size());
  auto bad_ivf = RouteIndex::Deserialize(v.Finish());
  ASSERT_FALSE(bad_ivf.ok());
  EXPECT_NE(bad_ivf.status().message().find("cell"), std::string::npos) << bad_ivf.status();
}

// Search parameters are bounded: a route image asking for a candidate list of 400
// million (FAISS sizes a search's heap by it) is refused on load, checksum or not.
TEST(SearchStructure, SearchParametersOutOfRangeAreRefused) {
  SearchStructureOptions hnsw, ivf;
  hnsw.kind = SearchKind::kHnsw;
  ivf.kind = SearchKind::kIvf;
  EXPECT_TRUE(CheckSearchOptions(hnsw).ok());
  EXPECT_TRUE(CheckSearchOptions(ivf).ok());
  SearchStructureOptions o = hnsw;
  o.hnsw_ef_search = kMaxHnswEf + 1;
  EXPECT_EQ(CheckSearchOptions(o).message(), "hnsw efSearch: expected 1..65536, got 65537");
  o.kind = SearchKind::kIvf;  // the HNSW fields are not IVF's
  EXPECT_TRUE(CheckSearchOptions(o).ok());
  o = hnsw;
  o.hnsw_m = 1;
  EXPECT_EQ(CheckSearchOptions(o).message(), "hnsw M: expected 2..1024, got 1");
  o = hnsw;
  o.hnsw_ef_construction = 0;
  EXPECT_NE(CheckSearchOptions(o).message().find("hnsw efConstruction"), std::string::npos);
  o = ivf;
  o.ivf_nlist = -1;
  EXPECT_NE(CheckSearchOptions(o).message().find("ivf nlist"), std::string::npos);
  o = ivf;
  o.ivf_nprobe = kMaxIvfCells + 1;
  EXPECT_NE(CheckSearchOptions(o).message().find("ivf nprobe"), std::string::npos);
  // A flat structure reads none of them (flat images of version 2 stored zeros).
  SearchStructureOptions flat;
  flat.hnsw_m = flat.hnsw_ef_search = flat.ivf_nprobe = 0;
  EXPECT_TRUE(CheckSearchOptions(flat).ok());

  RouteIndex index = IndexWith(SearchKind::kHnsw, Places(200, 14));
  std::string body = index.Serialize();
  body.resize(body.size() - 8);  // drop the checksum
  // The parameters as written: M 32, efConstruction 64, efSearch 128 in a row.
  const int32_t written[3] = {32, 64, 128};
  const size_t at = body.find(std::string(reinterpret_cast<const char*>(written), sizeof(written)));
  ASSERT_NE(at, std::string::npos);
  const int32_t huge = 400000000;
  std::memcpy(&body[at + 8], &huge, 4);
  ByteWriter w;
  w.Bytes(body.data(), body.size());
  auto back = RouteIndex::Deserialize(w.Finish());
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(back.status().message(),
            "route index: search parameters: hnsw efSearch: expected 1..65536, got 400000000");
}

}  // namespace
}  // namespace radarplace::place
