// The shared column lists (storage/rows/column_lists.h) on PgStatement.
#include "storage/postgres/postgres.h"
#include "storage/rows/column_lists.h"

namespace rivet::storage {

RIVET_MEASUREMENT_COLUMNS_FOR(PgStatement)

}  // namespace rivet::storage
