// dem_service: the DEM solver as a protocol service. Usage: dem_service --listen ENDPOINT
#include "DemService.hpp"
#include "armorflow/wire/ServiceMain.hpp"

int main(int argc, char** argv) {
  armorflow::dem_service::DemService service;
  return armorflow::wire::serviceMain(argc, argv, armorflow::wire::Role::Dem, "dem_service", service);
}
