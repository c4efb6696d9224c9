// cfd_service: the CFD solver as a protocol service. Usage: cfd_service --listen ENDPOINT
#include "CfdService.hpp"
#include "armorflow/wire/ServiceMain.hpp"

int main(int argc, char** argv) {
  armorflow::cfd_service::CfdService service;
  return armorflow::wire::serviceMain(argc, argv, armorflow::wire::Role::Cfd, "cfd_service", service);
}
