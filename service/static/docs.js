// Swagger UI on this server's OpenAPI document: the settings FastAPI's own /docs page uses, from a
// file instead of an inline script (the Content-Security-Policy allows none), and no online
// validator (the page must work with no network and send the document nowhere).
"use strict";
window.ui = SwaggerUIBundle({
  url: "/openapi.json",
  dom_id: "#swagger-ui",
  layout: "BaseLayout",
  deepLinking: true,
  showExtensions: true,
  showCommonExtensions: true,
  validatorUrl: null,
  presets: [SwaggerUIBundle.presets.apis, SwaggerUIBundle.SwaggerUIStandalonePreset],
});
